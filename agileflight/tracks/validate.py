"""Track validation: every constraint as a named check that passes or says why not.

The generators accept a candidate only when these same functions pass, so a generated track
always passes `agileflight tracks check` with the generator's thresholds.

The paper's constraints (appendix "Spline-Based Track Generation"): gate spacing, gates in
the padded bounds, start in the bounds, gate altitude range, and a curvature bound. Ours,
for flyability in this simulator (leaving the bounds or touching a frame is a crash): the
spline stays in the bounds, consecutive gates are joined by a turn the drone can make,
and the reference path keeps clear of every gate's frame (no gate behind a frame).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from agileflight.config import require
from agileflight.tracks import geometry
from agileflight.tracks.track import Track

_EPS = 1e-5  # [m] hand-written tracks sit exactly on limits (SplitS: 1.05 m gates); covers file rounding


@dataclass
class CheckConfig:
    """Thresholds of `check_track` (section `checks` of configs/tracks/generator.yaml)."""

    num_gates: tuple[int, int] = (3, 16)
    gate_spacing_min: float = 1.9       # d_g_min [m] between any two gate centres
    boundary_padding: float = 2.0       # delta_b [m] from the x/y bounds to gate centres
    frame_width: float = 0.25           # [m] frame around the opening; h_g = gate_size + 2 w
    kappa_max: float | None = 1.5       # [1/m] maximum curvature of a track's spline
    reach_kappa_max: float = 2.0        # [1/m] maximum curvature of the turn between gates
    clearance: float = 0.25             # [m] drone radius: path to frames, spline to bounds

    def __post_init__(self) -> None:
        lo, hi = self.num_gates
        require(2 <= lo <= hi, "num_gates", f"expected 2 <= min <= max, got {self.num_gates}")
        for f in ("gate_spacing_min", "boundary_padding", "frame_width", "reach_kappa_max", "clearance"):
            require(getattr(self, f) >= 0, f, "must be >= 0")
        require(self.kappa_max is None or self.kappa_max > 0, "kappa_max", "must be > 0 or null")

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, overrides: list[str] | None = None) -> "CheckConfig":
        from agileflight.tracks.cfgfile import load_section

        return load_section(cls, "checks", path, overrides)


@dataclass
class CheckResult:
    name: str
    ok: bool
    detail: str

    def __str__(self) -> str:
        return f"{'ok  ' if self.ok else 'FAIL'} {self.name}: {self.detail}"


def _gate_count(t: Track, c: CheckConfig) -> CheckResult:
    lo, hi = c.num_gates
    ok = lo <= t.num_gates <= hi
    return CheckResult("gate count", ok, f"{t.num_gates} gates" + ("" if ok else f", outside [{lo}, {hi}]"))


def _gate_spacing(t: Track, c: CheckConfig) -> CheckResult:
    d, i, j = geometry.pairwise_min_distance(t.positions)
    ok = d >= c.gate_spacing_min - _EPS
    where = f"gates {i} and {j} are {d:.2f} m apart" if i >= 0 else "fewer than two gates"
    return CheckResult("gate spacing", ok, f"{where} ({'>=' if ok else '<'} {c.gate_spacing_min:g} m)")


def _gates_in_bounds(t: Track, c: CheckConfig) -> CheckResult:
    b, p = t.bounds, c.boundary_padding
    lo, hi = b[:2] + p, b[3:5] - p
    xy = t.positions[:, :2]
    bad = np.nonzero(((xy < lo - _EPS) | (xy > hi + _EPS)).any(axis=1))[0]
    if len(bad) == 0:
        margin = float(np.min(np.concatenate([xy - lo, hi - xy])))
        return CheckResult("gates in padded bounds", True, f"{margin:.2f} m inside the {p:g} m padding")
    g = int(bad[0])
    return CheckResult(
        "gates in padded bounds", False,
        f"gate {g} at x={xy[g, 0]:.2f}, y={xy[g, 1]:.2f} is outside x in [{lo[0]:g}, {hi[0]:g}], "
        f"y in [{lo[1]:g}, {hi[1]:g}] (bounds less {p:g} m padding)",
    )


def _gate_altitude(t: Track, c: CheckConfig) -> CheckResult:
    half = t.gate_size / 2 + c.frame_width
    lo, hi = t.bounds[2] + half, t.bounds[5] - half
    z = t.positions[:, 2]
    bad = np.nonzero((z < lo - _EPS) | (z > hi + _EPS))[0]
    if len(bad):
        g = int(bad[0])
        return CheckResult("gate altitude", False,
                           f"gate {g} at z={z[g]:.2f} outside [{lo:.2f}, {hi:.2f}] (frame must fit in the bounds)")
    return CheckResult("gate altitude", True, f"z in [{z.min():.2f}, {z.max():.2f}] within [{lo:.2f}, {hi:.2f}]")


def _start_in_bounds(t: Track, c: CheckConfig) -> CheckResult:
    s, b = t.start_position, t.bounds
    ok = bool(np.all(s >= b[:3] - _EPS) and np.all(s <= b[3:] + _EPS))
    pos = f"start at ({s[0]:.2f}, {s[1]:.2f}, {s[2]:.2f})"
    return CheckResult("start in bounds", ok, pos + (" inside" if ok else " outside") + " the bounds")


def _spline_curvature(t: Track, c: CheckConfig) -> CheckResult:
    if t.spline is None or c.kappa_max is None:
        return CheckResult("spline curvature", True, "no spline" if t.spline is None else "not checked")
    k = float(geometry.polyline_curvature(t.spline).max())
    ok = k <= c.kappa_max
    return CheckResult("spline curvature", ok,
                       f"max {k:.2f} 1/m (radius {1 / max(k, 1e-9):.2f} m) {'<=' if ok else '>'} {c.kappa_max:g} 1/m")


def _spline_in_bounds(t: Track, c: CheckConfig) -> CheckResult:
    if t.spline is None:
        return CheckResult("spline in bounds", True, "no spline")
    lo, hi = t.bounds[:3] + c.clearance, t.bounds[3:] - c.clearance
    out = (t.spline < lo) | (t.spline > hi)
    if out.any():
        k = int(np.nonzero(out.any(axis=1))[0][0])
        p = t.spline[k]
        return CheckResult("spline in bounds", False,
                           f"spline leaves the bounds less {c.clearance:g} m at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})")
    margin = float(np.min(np.concatenate([t.spline - t.bounds[:3], t.bounds[3:] - t.spline])))
    return CheckResult("spline in bounds", True, f"comes {margin:.2f} m close to the bounds (>= {c.clearance:g} m)")


def reference_segments(t: Track, samples: int = 32) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hermite turns start->gate 0 and gate i->gate i+1 (closing the loop).

    Returns points [G+1, samples, 3], curvature [G+1, samples] and the segment labels'
    from-indices (-1 for the start)."""
    d = t.pass_directions
    start_dir = geometry.yaw_direction(t.start_yaw)[None]
    p0 = np.vstack([t.start_position[None], t.positions])
    d0 = np.vstack([start_dir, d])
    p1 = np.vstack([t.positions[:1], np.roll(t.positions, -1, axis=0)])
    d1 = np.vstack([d[:1], np.roll(d, -1, axis=0)])
    pts, kappa = geometry.hermite_segments(p0, d0, p1, d1, samples)
    return pts, kappa, np.arange(-1, t.num_gates)


def _seg_name(i: int, g: int) -> str:
    return "start to gate 0" if i < 0 else f"gate {i} to gate {(i + 1) % g}"


def _reachable(t: Track, c: CheckConfig) -> CheckResult:
    _, kappa, frm = reference_segments(t)
    worst = kappa.max(axis=1)
    s = int(np.argmax(worst))
    ok = worst[s] <= c.reach_kappa_max
    return CheckResult("consecutive gates reachable", ok,
                       f"sharpest turn {_seg_name(int(frm[s]), t.num_gates)}: {worst[s]:.2f} 1/m "
                       f"{'<=' if ok else '>'} {c.reach_kappa_max:g} 1/m")


def _clear_of_frames(t: Track, c: CheckConfig) -> CheckResult:
    seg_pts, _, frm = reference_segments(t)
    if t.spline is not None:
        paths = [("start to gate 0", seg_pts[0]), ("spline", t.spline)]
    else:
        paths = [(_seg_name(int(i), t.num_gates), p) for i, p in zip(frm, seg_pts)]
    worst = (np.inf, "", -1)
    for label, pts in paths:
        dist = geometry.frame_distance(pts, t.positions, t.yaws, t.gate_size / 2, c.frame_width)
        k = int(np.argmin(dist))
        if dist.flat[k] < worst[0]:
            worst = (float(dist.flat[k]), label, k % t.num_gates)
    d, label, g = worst
    ok = d >= c.clearance
    return CheckResult("path clear of frames", ok,
                       f"{label} passes {d:.2f} m from gate {g}'s frame ({'>=' if ok else '<'} {c.clearance:g} m)")


# In order of cost, cheapest first: the generators stop at the first failure.
CHECKS: list[tuple[str, Callable[[Track, CheckConfig], CheckResult]]] = [
    ("gate count", _gate_count),
    ("gate spacing", _gate_spacing),
    ("gates in padded bounds", _gates_in_bounds),
    ("gate altitude", _gate_altitude),
    ("start in bounds", _start_in_bounds),
    ("spline curvature", _spline_curvature),
    ("spline in bounds", _spline_in_bounds),
    ("consecutive gates reachable", _reachable),
    ("path clear of frames", _clear_of_frames),
]
CHECK_NAMES = [n for n, _ in CHECKS]


def check_track(track: Track, cfg: CheckConfig | None = None, only: list[str] | None = None) -> list[CheckResult]:
    """Run every check (or those named in `only`) and return all results."""
    cfg = cfg if cfg is not None else default_check_config()
    return [fn(track, cfg) for name, fn in CHECKS if only is None or name in only]


def first_failure(track: Track, cfg: CheckConfig, only: list[str]) -> str | None:
    """Name of the first failing check among `only` (in CHECKS order), or None."""
    for name, fn in CHECKS:
        if name in only and not fn(track, cfg).ok:
            return name
    return None


_DEFAULT: CheckConfig | None = None


def default_check_config() -> CheckConfig:
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = CheckConfig.from_yaml()
    return _DEFAULT
