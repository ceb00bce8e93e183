"""The informed track generator: the paper's Algorithm "Informed Racetrack Generation".

Per attempt: N_c control points uniform in the bounds with horizontal spacing >= d_min and
padding delta_b, re-centred by their mean; a closed periodic B-spline through them
(`splprep(per=1, s=smoothing)`); N_g gates at equal arc length, yawed along the tangent,
altitude clamped to [z_min + h_g/2, z_max - h_g/2]; start 2 m behind gate 0. The candidate
is accepted when every constraint holds (see `validate.py`), otherwise resampled; after
M attempts `TrackGenerationError` says which constraint kept failing.
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import BSpline, splprep

from agileflight.config import require
from agileflight.tracks import geometry
from agileflight.tracks.errors import TrackGenerationError, count_attempts
from agileflight.tracks.io import POS_DECIMALS, quantize
from agileflight.tracks.track import Track
from agileflight.tracks.validate import CheckConfig, first_failure

__all__ = ["SplineGeneratorConfig", "generate_spline_track", "TrackGenerationError"]

# The paper's constraint set C plus ours (curvature is the paper's "dynamic feasibility").
# Gate altitude holds by construction (the clamp).
GATE_CHECKS = ["gate spacing", "gates in padded bounds", "start in bounds"]
SPLINE_CHECKS = ["spline curvature", "spline in bounds", "consecutive gates reachable", "path clear of frames"]
ACCEPTANCE = GATE_CHECKS + SPLINE_CHECKS


@dataclass
class SplineGeneratorConfig:
    """Parameters of the spline generator (section `spline` of configs/tracks/generator.yaml)."""

    bounds: tuple[float, ...] = (-10.0, -8.0, 0.0, 14.0, 9.0, 6.0)  # B: xmin ymin zmin xmax ymax zmax
    gate_size: float = 1.5              # inner opening [m]
    frame_width: float = 0.25           # h_g = gate_size + 2 frame_width, the clamp's gate height
    num_gates: tuple[int, int] = (6, 8)  # N_g, drawn uniformly per track (inclusive)
    num_control_points: tuple[int, int] = (4, 7)  # N_c, drawn uniformly per attempt (inclusive)
    control_spacing_min: float = 5.0    # d_min: horizontal spacing of control points [m]
    boundary_padding: float = 2.0       # delta_b [m]
    smoothing: float = 0.0              # s of splprep (0: the spline interpolates the points)
    degree: int = 3                     # k of splprep
    gate_spacing_min: float = 3.0       # d_g_min [m]
    kappa_max: float | None = 1.5       # maximum spline curvature [1/m]; null disables
    reach_kappa_max: float = 2.0        # maximum curvature of the Hermite turn between gates
    clearance: float = 0.25             # drone radius [m]: spline to frames and to the bounds
    start_distance: float = 2.0         # start this far behind gate 0 [m]
    max_attempts: int = 1000            # M
    point_tries: int = 50               # draws per control point before the attempt fails
    arc_length_samples: int = 256       # trapezoid nodes of the arc-length integral
    spline_points: int = 256            # stored spline samples (equal arc length)
    skip_checks: tuple[str, ...] = ()    # acceptance checks not applied (names from ACCEPTANCE)

    def __post_init__(self) -> None:
        require(len(self.bounds) == 6 and all(self.bounds[i] < self.bounds[i + 3] for i in range(3)),
                "bounds", "expected [xmin, ymin, zmin, xmax, ymax, zmax] with min < max")
        for f in ("num_gates", "num_control_points"):
            lo, hi = getattr(self, f)
            require(0 < lo <= hi, f, f"expected 0 < min <= max, got {getattr(self, f)}")
        require(self.num_gates[0] >= 2, "num_gates", "at least 2 gates")
        require(self.num_control_points[0] > self.degree, "num_control_points",
                f"need more control points than the spline degree ({self.degree})")
        require(1 <= self.degree <= 5, "degree", "expected 1..5")
        require(self.smoothing >= 0, "smoothing", "must be >= 0")
        require(self.max_attempts >= 1, "max_attempts", "must be >= 1")
        require(self.arc_length_samples >= 64 and self.spline_points >= 16, "arc_length_samples",
                "need at least 64 quadrature nodes and 16 spline points")
        require(self.gate_size > 0, "gate_size", "must be > 0")
        unknown = [c for c in self.skip_checks if c not in ACCEPTANCE]
        require(not unknown, "skip_checks", f"unknown checks {unknown} (known: {', '.join(ACCEPTANCE)})")

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, overrides: list[str] | None = None) -> "SplineGeneratorConfig":
        from agileflight.tracks.cfgfile import load_section

        return load_section(cls, "spline", path, overrides)

    def check_config(self) -> CheckConfig:
        """The validator thresholds this generator accepts with."""
        return CheckConfig(num_gates=tuple(self.num_gates), gate_spacing_min=self.gate_spacing_min,
                           boundary_padding=self.boundary_padding, frame_width=self.frame_width,
                           kappa_max=self.kappa_max, reach_kappa_max=self.reach_kappa_max,
                           clearance=self.clearance)


# ---------------------------------------------------------------- the algorithm's steps
def sample_control_points(cfg: SplineGeneratorConfig, rng: np.random.Generator, n: int) -> np.ndarray | None:
    """N_c points uniform in B with padding and horizontal spacing, re-centred by their mean.

    Rejection sampling, point by point: each point is the first draw that keeps d_min from
    the points before it (draws come in small batches; unused ones are dropped). Returns
    None when a point finds no place in `point_tries` draws (bounds too tight)."""
    b = np.asarray(cfg.bounds)
    lo = np.array([b[0] + cfg.boundary_padding, b[1] + cfg.boundary_padding, b[2]])
    hi = np.array([b[3] - cfg.boundary_padding, b[4] - cfg.boundary_padding, b[5]])
    if np.any(lo >= hi):
        return None
    chosen: list[list[float]] = []
    dmin2 = cfg.control_spacing_min ** 2
    tries = 0
    while len(chosen) < n:
        for p in rng.uniform(lo, hi, size=(2 * n, 3)).tolist():  # plain floats: small loops are faster
            if tries == cfg.point_tries:
                return None
            tries += 1
            x, y = p[0], p[1]
            for q in chosen:
                if (x - q[0]) ** 2 + (y - q[1]) ** 2 < dmin2:
                    break
            else:
                chosen.append(p)
                tries = 0
                if len(chosen) == n:
                    break
    pts = np.array(chosen)
    pts += (lo + hi) / 2 - pts.mean(axis=0)  # translation keeps the spacing
    return np.round(pts, POS_DECIMALS) + 0.0  # stored in meta; refitting them is exact


def fit_spline(points: np.ndarray, cfg: SplineGeneratorConfig) -> BSpline:
    """Closed periodic B-spline through the points, s(u) for u in [0, 1].

    splprep gives (t, c, k); it is evaluated as one vector-valued BSpline (3x faster than
    splev's per-coordinate loop, same values)."""
    closed = np.vstack([points, points[:1]])  # per=1 ignores the last point but needs it
    (t, c, k), _ = splprep(closed.T, s=cfg.smoothing, k=cfg.degree, per=1, quiet=2)
    n = len(t) - k - 1
    return BSpline.construct_fast(np.asarray(t), np.ascontiguousarray(np.array(c).T[:n]), k)


def arc_length_table(spl: BSpline, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Parameters u in [0, 1] and the arc length s(u), by trapezoidal quadrature of |s'(u)|."""
    u = np.linspace(0.0, 1.0, samples + 1)
    d = spl(u, nu=1)
    speed = np.sqrt(np.einsum("ij,ij->i", d, d))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
    return u, s


def params_at_arc_length(u: np.ndarray, s: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    return np.interp(fractions * s[-1], s, u)


def place_gates(spl: BSpline, n_gates: int, cfg: SplineGeneratorConfig, table=None):
    """Gates at arc length iL/N_g, yaw from the tangent, altitude clamped.

    Returns positions [N_g, 3], yaws [N_g] and the spline parameters t_i."""
    u, s = table if table is not None else arc_length_table(spl, cfg.arc_length_samples)
    t = params_at_arc_length(u, s, np.arange(n_gates) / n_gates)
    pos = spl(t)
    tan = spl(t, nu=1)
    yaw = np.arctan2(tan[:, 1], tan[:, 0])
    half = cfg.gate_size / 2 + cfg.frame_width
    pos[:, 2] = np.clip(pos[:, 2], cfg.bounds[2] + half, cfg.bounds[5] - half)
    return pos, yaw, t


def spline_samples(spl: BSpline, table, count: int) -> np.ndarray:
    u, s = table
    return spl(params_at_arc_length(u, s, np.arange(count) / count))


def build_track(positions, yaws, spline, cfg: SplineGeneratorConfig, name: str) -> Track:
    start = positions[0] - cfg.start_distance * geometry.yaw_direction(yaws[0])
    return quantize(Track(name=name, positions=positions, yaws=yaws, gate_size=cfg.gate_size,
                          bounds=np.asarray(cfg.bounds, dtype=float), start_position=start,
                          start_yaw=float(yaws[0]), spline=spline))


# ---------------------------------------------------------------- the loop
def _gate_failure(pos: np.ndarray, yaw: np.ndarray, spline_length: float, cfg: SplineGeneratorConfig) -> str | None:
    """GATE_CHECKS on the raw candidate, before it becomes a Track: most attempts end here,
    so this stays cheap. Rounding to the file's precision moves a gate by < 1e-6 m, inside
    the validator's tolerance, so a candidate passing here passes `check_track` too."""
    skip = cfg.skip_checks
    if "gate spacing" not in skip:
        if spline_length < len(pos) * cfg.gate_spacing_min:  # a chord is shorter than its arc
            return "gate spacing"
        if geometry.pairwise_min_distance(pos)[0] < cfg.gate_spacing_min:
            return "gate spacing"
    b, p = np.asarray(cfg.bounds), cfg.boundary_padding
    xy = pos[:, :2]
    if "gates in padded bounds" not in skip and ((xy < b[:2] + p).any() or (xy > b[3:5] - p).any()):
        return "gates in padded bounds"
    start = pos[0] - cfg.start_distance * geometry.yaw_direction(yaw[0])
    if "start in bounds" not in skip and ((start < b[:3]).any() or (start > b[3:]).any()):
        return "start in bounds"
    return None


def generate_spline_track(cfg: SplineGeneratorConfig, rng: np.random.Generator, name: str = "spline",
                          stats: Counter | None = None) -> Track:
    """One valid spline track, or TrackGenerationError after cfg.max_attempts attempts.

    `stats`, when given, counts attempts and the failing constraint of each rejection."""
    n_gates = int(rng.integers(cfg.num_gates[0], cfg.num_gates[1] + 1))
    checks = cfg.check_config()
    failures: Counter = Counter()
    for attempt in range(1, cfg.max_attempts + 1):
        n_ctrl = int(rng.integers(cfg.num_control_points[0], cfg.num_control_points[1] + 1))
        ctrl = sample_control_points(cfg, rng, n_ctrl)
        if ctrl is None:
            failures["control-point spacing"] += 1
            continue
        spl = fit_spline(ctrl, cfg)
        table = arc_length_table(spl, cfg.arc_length_samples)
        pos, yaw, _ = place_gates(spl, n_gates, cfg, table)
        failed = _gate_failure(pos, yaw, float(table[1][-1]), cfg)
        if failed is None:
            samples = spline_samples(spl, table, cfg.spline_points)
            track = build_track(pos, yaw, samples, cfg, name)
            failed = first_failure(track, checks, [c for c in SPLINE_CHECKS if c not in cfg.skip_checks])
        if failed is None:
            track.meta = {"generator": "spline", "attempts": attempt, "smoothing": cfg.smoothing,
                          "degree": cfg.degree, "control_points": ctrl.tolist(),
                          "arc_length": round(float(table[1][-1]), 3)}
            count_attempts(stats, attempt, failures)
            return track
        failures[failed] += 1
    count_attempts(stats, cfg.max_attempts, failures)
    raise TrackGenerationError.after(cfg.max_attempts, failures, "spline")


def refit(track: Track, cfg: SplineGeneratorConfig | None = None) -> BSpline:
    """The spline of a generated track, rebuilt from its stored control points."""
    meta = track.meta
    if meta.get("generator") not in ("spline", "spline_wide"):
        raise ValueError(f"track {track.name}: not a spline track")
    cfg = cfg or SplineGeneratorConfig(smoothing=float(meta["smoothing"]), degree=int(meta["degree"]))
    return fit_spline(np.asarray(meta["control_points"], dtype=float), cfg)
