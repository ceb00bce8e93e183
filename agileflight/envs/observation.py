"""The paper's 40-value state observation, in the world frame or in the body frame.

frame "world" (the paper's): [R_WB first two columns (6), v (3), omega (3), previous action (4),
 drone-to-corner vectors of the next gate (12), corner-to-corner vectors from the next gate to
 the one after (12)]. Velocities and vectors are in the world frame, omega in the body frame.
frame "body": the same values seen from the drone, [world up (3), the next gate's pass
 direction (3), v, omega, previous action, the 24 corner vectors], every vector in the body
 frame.
gates (2: the paper's): how many gates ahead are observed. Each one past the second adds its
 12 corner-to-corner vectors from the gate before it, so that a policy can set up the line
 through the gate after next (a slalom's third gate) before it reaches the next one; the
 observation then has 16 + 12 * gates values (obs_dim). Flight is the same whichever way a track is turned about the vertical; in the world
 frame the policy has to learn that for every heading, in the body frame a layout looks the
 same whichever way it is turned (gravity, the one direction that matters, is observed).
Corners are always ordered top-left, top-right, bottom-right, bottom-left as seen when
flying through the gate.
distance_cap (m, 0: off): a gate farther than this (the next from the drone, the one after from
 the next) is observed as if it lay at that distance in the same direction, its shape kept. A
 layout larger than any training arena then looks like the largest one trained on instead of
 feeding the network values many normalizer stds beyond what it saw.
"""
from __future__ import annotations

import torch

from agileflight.sim.dynamics import rotation_matrix
from agileflight.sim.gates import Gates

GATES = 2  # gates observed ahead in the paper's observation
OBS_DIM = 40  # its size: obs_dim(GATES)
# The vision actor's state channels are the observation's first values, [R_WB columns, v, omega]:
# the paper's [R~, v, w] beside the image embedding (section "Policy Learning: From State to Vision")
PROPRIO_DIM = 12
ACTION_DIM = 4  # the previous action follows them in the observation
FRAMES = ("world", "body")


def obs_dim(gates: int = GATES) -> int:
    """Values of the state observation that observes `gates` gates ahead."""
    return PROPRIO_DIM + ACTION_DIM + 12 * gates


def gate_corners(gates: Gates) -> torch.Tensor:
    """[N, G, 4, 3] world corners of every gate's opening."""
    h = gates.half_size.view(-1, 1, 1)
    lat = torch.stack([-gates.sin, gates.cos, torch.zeros_like(gates.cos)], -1)  # left of the pass direction
    up = torch.zeros_like(lat)
    up[..., 2] = 1.0
    # (lateral, vertical) signs: top-left, top-right, bottom-right, bottom-left
    signs = torch.tensor([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]], device=lat.device)
    offs = signs[None, None, :, 0:1] * lat[:, :, None, :] + signs[None, None, :, 1:2] * up[:, :, None, :]
    return gates.centers[:, :, None, :] + h.unsqueeze(-1) * offs


def state_observation(
    quat: torch.Tensor,
    vel: torch.Tensor,
    omega: torch.Tensor,
    prev_action: torch.Tensor,
    pos: torch.Tensor,
    corners: torch.Tensor,
    next_gate: torch.Tensor,
    gate_count: torch.Tensor,
    frame: str = "world",
    distance_cap: float = 0.0,
    gates: int = GATES,
) -> torch.Tensor:
    n = pos.shape[0]
    rows = torch.arange(n, device=pos.device)
    seen = [corners[rows, (next_gate + i) % gate_count] for i in range(gates)]  # each [N, 4, 3]
    # vectors: the next gate's corners from the drone, then each gate's from the one before it
    rel = [seen[0] - pos[:, None, :]] + [b - a for a, b in zip(seen, seen[1:])]
    if distance_cap > 0:  # each gate is capped from the one before where it is, not where it is observed
        rel = [_capped(r, distance_cap) for r in rel]
    if frame == "body":
        return _body_observation(quat, vel, omega, prev_action, rel)
    w, x, y, z = quat.unbind(-1)
    # first two columns of R_WB
    rot = torch.stack(
        [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
         2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], -1)
    return torch.cat([rot, vel, omega, prev_action] + [r.reshape(n, 12) for r in rel], -1)


def _capped(rel: torch.Tensor, cap: float) -> torch.Tensor:
    """Corner vectors [N, 4, 3] with their mean (the gate's centre) shortened to at most `cap`."""
    centre = rel.mean(1, keepdim=True)
    d = centre.norm(dim=-1, keepdim=True)
    shrink = 1.0 - cap / d.clamp(min=cap)  # 0 within the cap
    return rel - shrink * centre


def _body_observation(quat, vel, omega, prev_action, rel) -> torch.Tensor:
    n = vel.shape[0]
    rot = rotation_matrix(quat)  # R_WB
    c1 = rel[0]  # the next gate's corners from the drone: differences keep its shape
    # the pass direction is left x up of the opening: (top-left - top-right) x (top-left - bottom-left)
    axis = torch.linalg.cross(c1[:, 0] - c1[:, 1], c1[:, 0] - c1[:, 3])
    axis = axis / axis.norm(dim=-1, keepdim=True)
    world = torch.cat([vel[:, None, :], axis[:, None, :]] + list(rel), 1)  # [N, 2 + 4 * gates, 3]
    body = world @ rot  # each row v^T R_WB = (R_WB^T v)^T: the vector in the body frame
    up = rot[:, 2, :]  # R_WB^T e_z: the third row of R_WB
    return torch.cat([up, body[:, 1], body[:, 0], omega, prev_action, body[:, 2:].reshape(n, -1)], -1)
