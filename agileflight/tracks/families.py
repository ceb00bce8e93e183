"""Track families beyond the paper's spline generator: the layouts people design.

The informed spline generator (spline.py) only accepts smooth loops: curvature at most
1.5 1/m, a gentle Hermite turn between consecutive gates, 6 to 8 gates 3 m apart. Racing
tracks that people build are not like that: a hairpin, a slalom, a split-S dive under a
gate, a ladder of climbing gates, a kite corner. These families make such tracks:

- `fourier`:  a closed curve of random Fourier harmonics (it may cross itself);
- `lissajous`: a Lissajous figure (a:b frequencies) with an altitude wave;
- `polygon`:  a random polygon with corners rounded to small radii and a gate on each
  corner and side;
- `elements`: a random polygon whose sides and corners carry racing elements: slalom,
  S-bend, ladder, split-S, tight corner (the hand-designed kind); its training-only
  variants add hairpins (`elements_wide`: two gates side by side, passed in opposite
  directions) and loops (`elements_loops`: the same with the U-turn beyond the first gate,
  the lobe of a figure).

Each family is a pure function of (config, rng). A candidate is kept when it passes the
flyability checks (`FLYABLE`: gate spacing, bounds, altitude, start pose, path in bounds
and clear of frames) and, for the out-of-family sets, when the spline generator would
reject it (`out_of_family`): so an out-of-family track is one the training generator of
the paper never produces.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from agileflight.config import require
from agileflight.tracks import geometry
from agileflight.tracks.errors import TrackGenerationError, count_attempts
from agileflight.tracks.io import quantize
from agileflight.tracks.track import Track
from agileflight.tracks.validate import CheckConfig, first_failure

FAMILIES = ("fourier", "lissajous", "polygon", "elements")
# What makes a track flyable here: the validator's checks, less the spline generator's
# smoothness limits (curvature and the Hermite turn between gates).
FLYABLE = ["gate count", "gate spacing", "gates in padded bounds", "gate altitude", "start in bounds",
           "spline in bounds", "path clear of frames"]
ELEMENTS = ("gate", "slalom", "s-bend", "ladder")
CORNERS = ("none", "tight", "split-s", "hairpin", "loop", "turnaround")


@dataclass
class FamilyConfig:
    """Parameters shared by the families (section `families` of configs/tracks/generator.yaml)."""

    bounds: tuple[float, ...] = (-10.0, -8.0, 0.0, 14.0, 9.0, 6.0)
    gate_size: float = 1.5
    frame_width: float = 0.25
    boundary_padding: float = 2.0
    num_gates: tuple[int, int] = (6, 10)      # curve families: gates per track (inclusive)
    gate_spacing_min: float = 1.9              # [m] the validator's flyable spacing
    clearance: float = 0.25                    # [m] drone radius: path to frames and bounds
    start_distance: float = 2.0
    fill: tuple[float, float] = (0.6, 1.0)     # fraction of the padded arena a curve spans
    altitude_range: tuple[float, float] = (0.0, 2.5)  # [m] peak-to-peak altitude change of a curve
    corner_radius: tuple[float, float] = (0.6, 2.0)   # [m] polygon corners, rounded
    polygon_vertices: tuple[int, int] = (3, 6)
    element_vertices: tuple[int, int] = (3, 5)
    stack_spacing: tuple[float, float] = (2.0, 2.5)   # [m] vertical spacing of a split-S pair
    # [m] how far below the highest gate position a split-S's upper gate sits; the pair moves up
    # where its lower gate would sit below the lowest one. The default keeps split-S dives near
    # the ceiling, as the out-of-family test set was drawn; a larger drop also dives low, as
    # SplitS does (upper gate 3.4 m, lower 1.42 m)
    stack_top_drop: tuple[float, float] = (0.0, 0.5)
    element_weights: tuple[float, ...] = (0.25, 0.3, 0.25, 0.2)  # of ELEMENTS, per polygon side
    corner_weights: tuple[float, ...] = (0.35, 0.45, 0.2, 0.0, 0.0, 0.0)  # of CORNERS, per polygon corner
    hairpin_width: tuple[float, float] = (2.5, 4.0)  # [m] a hairpin's second gate beside its first
    # a loop: its first gate loop_reach before the corner, the U-turn beyond it, the second
    # gate loop_width beside the first and loop_return back from the corner, passed the other way
    loop_reach: tuple[float, float] = (1.5, 4.0)   # [m]
    loop_width: tuple[float, float] = (2.0, 5.0)   # [m]
    loop_return: tuple[float, float] = (1.0, 6.0)  # [m]
    # a turnaround: one gate turnaround_reach before the corner and turnaround_width beside the
    # way in, facing back: the drone flies past it, turns round beyond it and comes back through
    # it from its far side (the gate on the way back from the apex of a figure's lobe)
    turnaround_reach: tuple[float, float] = (0.5, 3.0)  # [m]
    turnaround_width: tuple[float, float] = (1.5, 3.0)  # [m]
    max_attempts: int = 500
    curve_samples: int = 512

    def __post_init__(self) -> None:
        require(len(self.bounds) == 6 and all(self.bounds[i] < self.bounds[i + 3] for i in range(3)),
                "bounds", "expected [xmin, ymin, zmin, xmax, ymax, zmax] with min < max")
        for f in ("num_gates", "fill", "altitude_range", "corner_radius", "polygon_vertices",
                  "element_vertices", "stack_spacing", "stack_top_drop", "hairpin_width", "loop_reach", "loop_width",
                  "loop_return", "turnaround_reach", "turnaround_width"):
            lo, hi = getattr(self, f)
            require(0 <= lo <= hi, f, f"expected 0 <= min <= max, got {getattr(self, f)}")
        require(self.num_gates[0] >= 3, "num_gates", "at least 3 gates")
        require(self.polygon_vertices[0] >= 3 and self.element_vertices[0] >= 3,
                "polygon_vertices", "a polygon needs at least 3 vertices")
        require(0 < self.fill[1] <= 1, "fill", "expected fractions in (0, 1]")
        require(self.max_attempts >= 1, "max_attempts", "must be >= 1")
        for f, names in (("element_weights", ELEMENTS), ("corner_weights", CORNERS)):
            w = getattr(self, f)
            require(len(w) == len(names) and min(w) >= 0 and sum(w) > 0, f,
                    f"expected {len(names)} weights >= 0 ({', '.join(names)}), not all 0, got {w}")

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, overrides: list[str] | None = None) -> "FamilyConfig":
        from agileflight.tracks.cfgfile import load_section

        return load_section(cls, "families", path, overrides)

    def check_config(self) -> CheckConfig:
        return CheckConfig(num_gates=(3, 12), gate_spacing_min=self.gate_spacing_min,
                           boundary_padding=self.boundary_padding, frame_width=self.frame_width,
                           kappa_max=None, clearance=self.clearance)

    @property
    def gate_half_height(self) -> float:
        return self.gate_size / 2 + self.frame_width


# ---------------------------------------------------------------- curves to tracks
def _tangent_yaws(points: np.ndarray) -> np.ndarray:
    tan = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    return np.arctan2(tan[:, 1], tan[:, 0])


def fit_to_arena(curve: np.ndarray, cfg: FamilyConfig, rng: np.random.Generator) -> np.ndarray:
    """Scale and centre a closed curve [K, 3] (any units) into the padded arena.

    x and y each span their own random fraction `fill` of the padded box (a Lissajous
    figure kept at its aspect ratio would sit in a narrow strip of the arena); altitude is mapped onto a random peak-to-peak range inside the frame-fitting band."""
    b = np.asarray(cfg.bounds, dtype=float)
    lo = b[:2] + cfg.boundary_padding
    hi = b[3:5] - cfg.boundary_padding
    xy = curve[:, :2] - (curve[:, :2].max(0) + curve[:, :2].min(0)) / 2
    span = np.maximum(xy.max(0) - xy.min(0), 1e-9)
    scale = (hi - lo) / span * rng.uniform(*cfg.fill, size=2)
    xy = xy * scale + (lo + hi) / 2
    z_lo, z_hi = b[2] + cfg.gate_half_height, b[5] - cfg.gate_half_height
    dz = min(rng.uniform(*cfg.altitude_range), z_hi - z_lo)
    zc = curve[:, 2] - curve[:, 2].min()
    zc = zc / zc.max() if zc.max() > 1e-9 else zc
    z0 = rng.uniform(z_lo, z_hi - dz)
    return np.column_stack([xy, z0 + dz * zc])


def track_from_curve(curve: np.ndarray, n_gates: int, cfg: FamilyConfig, name: str, family: str,
                     offset: float = 0.0) -> Track:
    """Gates at equal arc length along a closed curve, facing along it; start behind gate 0.

    The curve is stored as the track's spline (resampled), so the validator checks the path
    the gates were placed on."""
    dense = geometry.resample_closed(curve, cfg.curve_samples)
    loop = np.vstack([dense, dense[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(loop, axis=0), axis=1))])
    at = (offset + np.arange(n_gates) / n_gates) % 1.0 * s[-1]
    idx = np.searchsorted(s, at, side="right") - 1
    frac = ((at - s[idx]) / np.maximum(s[idx + 1] - s[idx], 1e-12))[:, None]
    pos = loop[idx] * (1 - frac) + loop[idx + 1] * frac
    yaw_all = _tangent_yaws(dense)
    yaw = yaw_all[idx % len(dense)]
    return make_track(pos, yaw, cfg, name, family, spline=geometry.resample_closed(dense, 256))


def make_track(pos: np.ndarray, yaw: np.ndarray, cfg: FamilyConfig, name: str, family: str,
               spline: np.ndarray | None = None) -> Track:
    pos = np.asarray(pos, dtype=float).copy()
    z_lo = cfg.bounds[2] + cfg.gate_half_height
    z_hi = cfg.bounds[5] - cfg.gate_half_height
    pos[:, 2] = np.clip(pos[:, 2], z_lo, z_hi)
    start = pos[0] - cfg.start_distance * geometry.yaw_direction(yaw[0])
    start[2] = max(start[2], cfg.bounds[2] + 0.3)
    track = quantize(Track(name=name, positions=pos, yaws=np.asarray(yaw, dtype=float), gate_size=cfg.gate_size,
                           bounds=np.asarray(cfg.bounds, dtype=float), start_position=start,
                           start_yaw=float(yaw[0]), spline=spline))
    track.meta = {"generator": family}
    return track


# ---------------------------------------------------------------- the curve families
def fourier_curve(cfg: FamilyConfig, rng: np.random.Generator) -> np.ndarray:
    """x(θ), y(θ): an ellipse plus random harmonics 2..4 (amplitude ~1/k); z: harmonics 1..3."""
    th = np.linspace(0.0, 2 * np.pi, cfg.curve_samples, endpoint=False)
    ks = np.arange(2, 5)
    amp = rng.uniform(-0.45, 0.45, size=(2, 2, len(ks))) / ks
    x = np.cos(th) + (amp[0, 0, :, None] * np.cos(ks[:, None] * th) + amp[0, 1, :, None] * np.sin(ks[:, None] * th)).sum(0)
    y = rng.uniform(0.5, 1.0) * np.sin(th) + (amp[1, 0, :, None] * np.cos(ks[:, None] * th)
                                              + amp[1, 1, :, None] * np.sin(ks[:, None] * th)).sum(0)
    kz = np.arange(1, 4)
    bz = rng.uniform(-1, 1, size=(len(kz),)) / kz
    z = (bz[:, None] * np.sin(kz[:, None] * th + rng.uniform(0, 2 * np.pi, size=(len(kz), 1)))).sum(0)
    return np.column_stack([x, y, z])


LISSAJOUS_RATIOS = ((1, 2), (2, 1), (2, 3), (3, 2), (1, 3), (3, 1))


def lissajous_curve(cfg: FamilyConfig, rng: np.random.Generator) -> np.ndarray:
    a, b = LISSAJOUS_RATIOS[int(rng.integers(len(LISSAJOUS_RATIOS)))]
    th = np.linspace(0.0, 2 * np.pi, cfg.curve_samples, endpoint=False)
    delta = rng.uniform(0.25, 0.75) * np.pi / max(a, b)  # away from the retracing phases
    c = int(rng.integers(1, 3))
    z = np.sin(c * th + rng.uniform(0, 2 * np.pi))
    return np.column_stack([np.sin(a * th + delta), np.sin(b * th), z])


def _star_polygon(cfg: FamilyConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """n vertices [n, 2] of a star-shaped polygon in the padded arena, counter-clockwise
    or clockwise at random, with a random altitude per vertex."""
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    ang += rng.uniform(0, 2 * np.pi)
    r = rng.uniform(0.45, 1.0, n)
    pts = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    if rng.random() < 0.5:
        pts = pts[::-1]
    return pts


def _fillet(vertices: np.ndarray, radii: np.ndarray, per_arc: int = 24) -> tuple[np.ndarray, list[int]]:
    """A closed polyline [K, 3] through the polygon with each corner rounded by its radius
    (the fillet tangent to both sides, shortened where a side is too short).
    Returns the polyline and, per vertex, the index of its arc's midpoint."""
    n = len(vertices)
    out, apex = [], []
    for i in range(n):
        p_prev, p, p_next = vertices[i - 1], vertices[i], vertices[(i + 1) % n]
        a = p_prev[:2] - p[:2]
        c = p_next[:2] - p[:2]
        la, lc = np.linalg.norm(a), np.linalg.norm(c)
        ua, uc = a / la, c / lc
        half = math.acos(float(np.clip(ua @ uc, -1.0, 1.0))) / 2  # half the interior angle
        r = radii[i]
        t = r / max(math.tan(half), 1e-6)  # tangent length from the vertex
        t = min(t, 0.45 * la, 0.45 * lc)
        r = t * math.tan(half)
        p1 = p[:2] + ua * t
        p2 = p[:2] + uc * t
        bis = ua + uc
        bis /= max(np.linalg.norm(bis), 1e-12)
        centre = p[:2] + bis * (r / max(math.sin(half), 1e-6))
        a1 = math.atan2(*(p1 - centre)[::-1])
        a2 = math.atan2(*(p2 - centre)[::-1])
        d = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi  # the short way round
        arc = centre + r * np.column_stack([np.cos(a1 + d * np.linspace(0, 1, per_arc)),
                                            np.sin(a1 + d * np.linspace(0, 1, per_arc))])
        z = np.full((per_arc, 1), p[2])
        apex.append(len(out) * per_arc + per_arc // 2)
        out.append(np.hstack([arc, z]))
    return np.vstack(out), apex


def _arena_polygon(cfg: FamilyConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """A star polygon scaled into the padded arena with a random altitude per vertex [n, 3]."""
    pts = _star_polygon(cfg, rng, n)
    z = rng.uniform(0, 1, n)
    return fit_to_arena(np.column_stack([pts, z]), cfg, rng)


def polygon_track(cfg: FamilyConfig, rng: np.random.Generator, name: str) -> Track:
    """A rounded polygon: one gate at each corner's apex and one on each long side."""
    n = int(rng.integers(cfg.polygon_vertices[0], cfg.polygon_vertices[1] + 1))
    verts = _arena_polygon(cfg, rng, n)
    path, apex = _fillet(verts, rng.uniform(*cfg.corner_radius, size=n))
    apex_points = path[apex]
    dense = geometry.resample_closed(path, 1024)  # equal arc length: index distance is distance
    idx = [int(np.argmin(np.linalg.norm(dense - q, axis=1))) for q in apex_points]
    yaws = _tangent_yaws(dense)
    pos, yaw = [], []
    for i in range(n):
        k, nxt = idx[i], idx[(i + 1) % n]
        pos.append(dense[k])
        yaw.append(yaws[k])
        gap = (nxt - k) % len(dense)
        if np.linalg.norm(dense[nxt, :2] - dense[k, :2]) > 7.0:  # a long side gets its own gate
            mid = (k + gap // 2) % len(dense)
            pos.append(dense[mid])
            yaw.append(yaws[mid])
    path = dense
    return make_track(np.array(pos), np.array(yaw), cfg, name, "polygon", spline=geometry.resample_closed(path, 256))


# ---------------------------------------------------------------- racing elements
def _side_gates(kind: str, a: np.ndarray, b: np.ndarray, rng: np.random.Generator, cfg: FamilyConfig):
    """Gates of one element on the side from a to b (3D points): positions, yaws."""
    d = b[:2] - a[:2]
    length = float(np.linalg.norm(d))
    u = d / length
    v = np.array([-u[1], u[0]])
    heading = math.atan2(u[1], u[0])
    z0 = 0.5 * (a[2] + b[2])

    def at(s, lat, z):
        return np.array([*(a[:2] + u * s + v * lat), z])

    if kind == "slalom":
        count = 3 if length < 12 else 4
        spacing = min(rng.uniform(2.5, 3.5), length / (count + 1))
        amp = rng.uniform(0.8, 1.8) * rng.choice([-1, 1])
        s0 = (length - spacing * (count - 1)) / 2
        return [at(s0 + k * spacing, amp * (-1) ** k, z0) for k in range(count)], [heading] * count
    if kind == "s-bend":
        jog = rng.uniform(1.5, 3.0) * rng.choice([-1, 1])
        run = rng.uniform(2.5, 4.0)
        ang = math.atan2(jog, run)
        s0 = length / 2 - run / 2
        return [at(s0, 0.0, z0), at(s0 + run, jog, z0)], [heading + ang, heading + ang * 0.0]
    if kind == "ladder":
        count = 3
        spacing = min(rng.uniform(2.5, 3.5), length / (count + 1))
        lo = cfg.bounds[2] + cfg.gate_half_height
        hi = cfg.bounds[5] - cfg.gate_half_height
        step = rng.uniform(0.8, 1.4) * rng.choice([-1, 1])
        z_start = float(np.clip(z0 - step * (count - 1) / 2, lo, hi))
        s0 = (length - spacing * (count - 1)) / 2
        return [at(s0 + k * spacing, 0.0, z_start + step * k) for k in range(count)], [heading] * count
    return [at(length / 2, 0.0, z0)], [heading]  # "gate"


def _corner_gates(kind: str, prev: np.ndarray, p: np.ndarray, nxt: np.ndarray, rng: np.random.Generator,
                  cfg: FamilyConfig):
    h_in = math.atan2(*(p[:2] - prev[:2])[::-1])
    h_out = math.atan2(*(nxt[:2] - p[:2])[::-1])
    if kind == "tight":
        bis = h_in + ((h_out - h_in + math.pi) % (2 * math.pi) - math.pi) / 2
        return [p.copy()], [bis]
    if kind == "split-s":
        hi_z = cfg.bounds[5] - cfg.gate_half_height - rng.uniform(*cfg.stack_top_drop)
        lo_z = hi_z - rng.uniform(*cfg.stack_spacing)
        lift = max(0.0, cfg.bounds[2] + cfg.gate_half_height - lo_z)
        hi_z, lo_z = hi_z + lift, lo_z + lift
        top = np.array([p[0], p[1], hi_z])
        bottom = np.array([p[0], p[1], lo_z])
        return [top, bottom], [h_in, h_out]
    if kind in ("hairpin", "loop", "turnaround"):
        # gates passed against the way in, a U-turn to the polygon's inside: u along the way
        # in, `inside` across it
        turn = (h_out - h_in + math.pi) % (2 * math.pi) - math.pi
        u = np.array([math.cos(h_in), math.sin(h_in), 0.0])
        inside = (1.0 if turn >= 0 else -1.0) * np.array([-u[1], u[0], 0.0])
        if kind == "turnaround":  # one gate beside the way in, facing back, no gate at the apex
            gate = p - rng.uniform(*cfg.turnaround_reach) * u + rng.uniform(*cfg.turnaround_width) * inside
            return [gate], [h_in + math.pi + rng.uniform(-0.5, 0.5)]
        if kind == "hairpin":  # a gate at the apex, then one beside it: a U-turn of a few metres
            back = p + rng.uniform(*cfg.hairpin_width) * inside - rng.uniform(0.0, 1.5) * u
            return [p.copy(), back], [h_in, h_in + math.pi + rng.uniform(-0.25, 0.25)]
        # a loop, the lobe of a figure: a gate on the way in, the U-turn beyond it with no gate, a
        # gate on the way back; the next gate lies behind or beside the last, not ahead of it
        first = p - rng.uniform(*cfg.loop_reach) * u
        back = p + rng.uniform(*cfg.loop_width) * inside - rng.uniform(*cfg.loop_return) * u
        return [first, back], [h_in, h_in + math.pi + rng.uniform(-0.5, 0.5)]
    return [], []


def elements_track(cfg: FamilyConfig, rng: np.random.Generator, name: str) -> Track:
    """A random polygon whose sides carry racing elements and whose corners may be tight
    corners (a gate at the apex), a split-S (two stacked gates, the lower passed the
    other way after a dive), a hairpin (two gates side by side, passed in opposite
    directions), a loop (the same with the U-turn beyond the first gate) or a turnaround
    (one gate beside the way in, facing back, entered from its far side). At least one
    element or corner is not a plain gate."""
    n = int(rng.integers(cfg.element_vertices[0], cfg.element_vertices[1] + 1))
    verts = _arena_polygon(cfg, rng, n)
    side_p = np.asarray(cfg.element_weights, dtype=float) / sum(cfg.element_weights)
    corner_p = np.asarray(cfg.corner_weights, dtype=float) / sum(cfg.corner_weights)
    pos, yaw, kinds = [], [], []
    pairs: dict[str, list[int]] = {"hairpin": [], "loop": [], "turnaround": []}  # index of each one's first gate
    for i in range(n):
        side = ELEMENTS[int(rng.choice(len(ELEMENTS), p=side_p))]
        p, y = _side_gates(side, verts[i], verts[(i + 1) % n], rng, cfg)
        pos += p
        yaw += y
        corner = CORNERS[int(rng.choice(len(CORNERS), p=corner_p))]
        p, y = _corner_gates(corner, verts[i], verts[(i + 1) % n], verts[(i + 2) % n], rng, cfg)
        if corner in pairs:
            pairs[corner].append(len(pos))
        pos += p
        yaw += y
        kinds += [side, corner]
    if all(k in ("gate", "none") for k in kinds):
        kinds[0] = "slalom"
        p, y = _side_gates("slalom", verts[0], verts[1], rng, cfg)
        first = len(_side_gates("gate", verts[0], verts[1], rng, cfg)[0])
        pos, yaw = p + pos[first:], y + yaw[first:]
        pairs = {k: [h + len(p) - first for h in v] for k, v in pairs.items()}
    track = make_track(np.array(pos), np.array(yaw), cfg, name, "elements")
    track.meta["elements"] = kinds
    for kind, firsts in pairs.items():
        if firsts:
            track.meta[f"{kind}s"] = firsts
    return track


def alongside_fraction(curve: np.ndarray, distance: float = 1.5, apart: float = 0.1) -> float:
    """Fraction of a closed curve's points that have a point within `distance` [m] of them
    which is more than `apart` of the loop away: a crossing touches a few percent of the
    curve, a curve that runs back along itself (a retraced Lissajous figure) much more."""
    pts = geometry.resample_closed(curve, 128)
    d = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)
    k = np.arange(len(pts))
    gap = np.abs(k[:, None] - k[None, :])
    far = np.minimum(gap, len(pts) - gap) > apart * len(pts)
    return float(((d < distance) & far).any(axis=1).mean())


def _curve_family(curve_fn: Callable) -> Callable:
    def build(cfg: FamilyConfig, rng: np.random.Generator, name: str) -> Track | None:
        curve = fit_to_arena(curve_fn(cfg, rng), cfg, rng)
        n = int(rng.integers(cfg.num_gates[0], cfg.num_gates[1] + 1))
        if alongside_fraction(curve) > 0.2:
            return None
        track = track_from_curve(curve, n, cfg, name, curve_fn.__name__.replace("_curve", ""), rng.uniform())
        return track
    return build


# A builder returns None for a candidate that is not a race track at all (see alongside_fraction).
BUILDERS: dict[str, Callable[[FamilyConfig, np.random.Generator, str], Track | None]] = {
    "fourier": _curve_family(fourier_curve),
    "lissajous": _curve_family(lissajous_curve),
    "polygon": polygon_track,
    "elements": elements_track,
}


# ---------------------------------------------------------------- acceptance
def out_of_family(track: Track, spline_checks: CheckConfig) -> list[str]:
    """The spline generator's acceptance checks this track fails (empty: the generator
    could have made it). Gate count, spacing and the smoothness checks all count."""
    from agileflight.tracks.spline import ACCEPTANCE
    from agileflight.tracks.validate import check_track

    names = ["gate count", *ACCEPTANCE]
    return [r.name for r in check_track(track, spline_checks, only=names) if not r.ok]


def generate_family_track(family: str, cfg: FamilyConfig, rng: np.random.Generator, name: str | None = None,
                          stats: Counter | None = None, require_out_of: CheckConfig | None = None) -> Track:
    """One flyable track of `family`; with `require_out_of` (the spline generator's checks),
    one that those checks reject. TrackGenerationError after cfg.max_attempts."""
    if family not in BUILDERS:
        raise ValueError(f"unknown track family {family!r} (known: {', '.join(FAMILIES)})")
    build = BUILDERS[family]
    checks = cfg.check_config()
    failures: Counter = Counter()
    for attempt in range(1, cfg.max_attempts + 1):
        track = build(cfg, rng, name or family)
        if track is None:
            failures["path runs alongside itself"] += 1
            continue
        failed = first_failure(track, checks, FLYABLE)
        if failed is None and require_out_of is not None:
            fails = out_of_family(track, require_out_of)
            failed = None if fails else "inside the spline generator's family"
            track.meta["out_of_family"] = fails
        if failed is None:
            track.meta["attempts"] = attempt
            count_attempts(stats, attempt, failures)
            return track
        failures[failed] += 1
    count_attempts(stats, cfg.max_attempts, failures)
    raise TrackGenerationError.after(cfg.max_attempts, failures, family)
