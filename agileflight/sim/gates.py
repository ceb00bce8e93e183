"""Gates and world: in-order gate passing, traversal error, and collisions, batched.

Each drone has its own row of gates, padded to the batch's largest gate count with a mask.
A gate is a square opening (half side h) in a vertical plane, with a square frame of width
`frame_width` and depth `frame_depth` around it. Local gate coordinates of a point:
u along the pass direction, a lateral (left of the pass direction), b up.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import torch

from agileflight.config import require


@dataclass
class Gates:
    centers: torch.Tensor  # [N, G, 3]
    yaws: torch.Tensor  # [N, G] pass direction (cos yaw, sin yaw, 0)
    mask: torch.Tensor  # [N, G] bool, False on padding
    count: torch.Tensor  # [N] long, real gates per row
    half_size: torch.Tensor  # [N] half of the inner opening
    bounds: torch.Tensor  # [N, 6] xmin ymin zmin xmax ymax zmax
    cos: torch.Tensor = field(init=False)
    sin: torch.Tensor = field(init=False)

    def __post_init__(self) -> None:
        self.cos = torch.cos(self.yaws)
        self.sin = torch.sin(self.yaws)

    @property
    def num(self) -> int:
        return self.centers.shape[0]

    @property
    def max_gates(self) -> int:
        return self.centers.shape[1]

    def assign(self, idx: torch.Tensor, other: "Gates") -> None:
        """Replace rows `idx` with `other`'s rows (other must not have more gates than self)."""
        if other.max_gates > self.max_gates:
            raise ValueError(f"a track with {other.max_gates} gates does not fit rows of {self.max_gates}")
        g = other.max_gates
        pad = self.max_gates - g
        def padded(t, fill_last=True):
            if pad == 0:
                return t
            tail = t[:, -1:].expand(t.shape[0], pad, *t.shape[2:]) if fill_last else torch.zeros_like(t[:, :1]).expand(t.shape[0], pad, *t.shape[2:])
            return torch.cat([t, tail], 1)
        self.centers[idx] = padded(other.centers)
        self.yaws[idx] = padded(other.yaws)
        self.mask[idx] = padded(other.mask, fill_last=False)
        self.count[idx] = other.count
        self.half_size[idx] = other.half_size
        self.bounds[idx] = other.bounds
        self.__post_init__()


@dataclass
class GateGeometry:
    frame_width: float = 0.25  # width of the frame around the opening [m]
    frame_depth: float = 0.1  # thickness of the frame along the pass direction [m]
    # [m] added to the drone's collision radius against frames (not the ground): a training-time
    # margin that teaches passing gates with room to spare; evaluation flies with none
    clearance: float = 0.0

    def __post_init__(self) -> None:
        require(self.clearance >= 0, "clearance", f"must be >= 0, got {self.clearance}")


def to_local(pos: torch.Tensor, gates: Gates):
    """Drone positions [N, 3] in every gate's frame: (u, a, b), each [N, G]."""
    rel = pos.unsqueeze(1) - gates.centers
    u = rel[..., 0] * gates.cos + rel[..., 1] * gates.sin
    a = -rel[..., 0] * gates.sin + rel[..., 1] * gates.cos
    return u, a, rel[..., 2]


def frame_distance(u, a, b, half: torch.Tensor, geo: GateGeometry) -> torch.Tensor:
    """Distance from local points to the solid frame (outer square minus opening, extruded)."""
    h = half.unsqueeze(-1)
    outer = h + geo.frame_width
    du = (u.abs() - 0.5 * geo.frame_depth).clamp(min=0.0)
    m = torch.maximum(a.abs(), b.abs())
    # inside the opening: nearest frame point is on the inner edge
    d_inner = torch.sqrt(du * du + (h - m).clamp(min=0.0) ** 2)
    # outside the outer square: distance to the outer box
    ea = (a.abs() - outer).clamp(min=0.0)
    eb = (b.abs() - outer).clamp(min=0.0)
    d_outer = torch.sqrt(du * du + ea * ea + eb * eb)
    return torch.where(m < h, d_inner, torch.where(m > outer, d_outer, du))


def opening_distance(pos: torch.Tensor, center: torch.Tensor, cos: torch.Tensor, sin: torch.Tensor,
                     half: torch.Tensor) -> torch.Tensor:
    """Distance [N] from points pos [N, 3] to the square of half side `half` [N] centred at
    `center` [N, 3] in the vertical plane across the pass direction (cos, sin, 0) [N] (a
    gate's `Gates.cos`, `Gates.sin`): the set of points through which a drone passes the gate
    cleanly when half is the opening less its radius. The local axes are to_local's."""
    rel = pos - center
    u = rel[:, 0] * cos + rel[:, 1] * sin
    a = -rel[:, 0] * sin + rel[:, 1] * cos
    ea = (a.abs() - half).clamp(min=0.0)
    eb = (rel[:, 2].abs() - half).clamp(min=0.0)
    return torch.sqrt(u * u + ea * ea + eb * eb)


@dataclass
class GateEvents:
    passed: torch.Tensor  # [N] bool: the next gate was passed cleanly this step
    error: torch.Tensor  # [N] traversal error of that pass (0 where none)
    hit_gate: torch.Tensor  # [N] bool: touched a gate frame
    hit_ground: torch.Tensor  # [N] bool
    out_of_bounds: torch.Tensor  # [N] bool

    @property
    def crashed(self) -> torch.Tensor:
        return self.hit_gate | self.hit_ground | self.out_of_bounds


def check_gates(
    prev_pos: torch.Tensor,
    pos: torch.Tensor,
    next_gate: torch.Tensor,
    gates: Gates,
    radius: float,
    geo: GateGeometry,
) -> GateEvents:
    """Gate passing and collisions for the motion prev_pos -> pos of one control step.

    The segment test catches a crossing however fast the drone is; the end-point distance
    test catches grazing a frame without crossing its plane.
    """
    u0, a0, b0 = to_local(prev_pos, gates)
    u1, a1, b1 = to_local(pos, gates)
    crossed = ((u0 < 0) & (u1 >= 0)) | ((u0 > 0) & (u1 <= 0))
    t = u0 / torch.where(crossed, u0 - u1, torch.ones_like(u0))
    ac = a0 + t * (a1 - a0)
    bc = b0 + t * (b1 - b0)
    mc = torch.maximum(ac.abs(), bc.abs())
    h = gates.half_size.unsqueeze(-1)
    r = radius + geo.clearance  # against the frames
    inside = mc < h - r
    hit_at_crossing = crossed & (mc >= h - r) & (mc <= h + geo.frame_width + r)
    hit_end = frame_distance(u1, a1, b1, gates.half_size, geo) < r
    hit_gate = ((hit_at_crossing | hit_end) & gates.mask).any(-1)

    is_next = torch.nn.functional.one_hot(next_gate, gates.max_gates).bool()
    forward = (u0 < 0) & (u1 >= 0)
    clean = forward & inside & is_next & gates.mask
    passed = clean.any(-1) & ~hit_gate
    err = torch.sqrt(ac * ac + bc * bc)
    error = torch.where(passed, (err * clean).sum(-1), torch.zeros_like(passed, dtype=pos.dtype))

    lo, hi = gates.bounds[:, :3], gates.bounds[:, 3:]
    out = ((pos < lo) | (pos > hi)).any(-1)
    ground = pos[:, 2] < radius
    return GateEvents(passed, error, hit_gate, ground, out)
