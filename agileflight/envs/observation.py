"""The paper's 40-value state observation, in the world frame or in the body frame.

frame "world" (the paper's): [R_WB first two columns (6), v (3), omega (3), previous action (4),
 drone-to-corner vectors of the next gate (12), corner-to-corner vectors from the next gate to
 the one after (12)]. Velocities and vectors are in the world frame, omega in the body frame.
frame "body": the same values seen from the drone, [world up (3), the next gate's pass
 direction (3), v, omega, previous action, the 24 corner vectors], every vector in the body
 frame. Flight is the same whichever way a track is turned about the vertical; in the world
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

OBS_DIM = 40
# The vision actor's state channels are the observation's first values, [R_WB columns, v, omega]:
# the paper's [R~, v, w] beside the image embedding (section "Policy Learning: From State to Vision")
PROPRIO_DIM = 12
ACTION_DIM = 4  # the previous action follows them in the observation
FRAMES = ("world", "body")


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
) -> torch.Tensor:
    n = pos.shape[0]
    rows = torch.arange(n, device=pos.device)
    after = (next_gate + 1) % gate_count
    c1 = corners[rows, next_gate]  # [N, 4, 3]
    c2 = corners[rows, after]
    if distance_cap > 0:  # the gate after is capped from the next gate where it is, not where it is observed
        after_next = _capped(c2 - c1, distance_cap)
        c1 = pos[:, None, :] + _capped(c1 - pos[:, None, :], distance_cap)
        c2 = c1 + after_next
    if frame == "body":
        return _body_observation(quat, vel, omega, prev_action, pos, c1, c2)
    w, x, y, z = quat.unbind(-1)
    # first two columns of R_WB
    rot = torch.stack(
        [1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y),
         2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)], -1)
    return torch.cat(
        [rot, vel, omega, prev_action, (c1 - pos[:, None, :]).reshape(n, 12), (c2 - c1).reshape(n, 12)], -1
    )


def _capped(rel: torch.Tensor, cap: float) -> torch.Tensor:
    """Corner vectors [N, 4, 3] with their mean (the gate's centre) shortened to at most `cap`."""
    centre = rel.mean(1, keepdim=True)
    d = centre.norm(dim=-1, keepdim=True)
    shrink = 1.0 - cap / d.clamp(min=cap)  # 0 within the cap
    return rel - shrink * centre


def _body_observation(quat, vel, omega, prev_action, pos, c1, c2) -> torch.Tensor:
    n = pos.shape[0]
    rot = rotation_matrix(quat)  # R_WB
    # the pass direction is left x up of the opening: (top-left - top-right) x (top-left - bottom-left)
    axis = torch.linalg.cross(c1[:, 0] - c1[:, 1], c1[:, 0] - c1[:, 3])
    axis = axis / axis.norm(dim=-1, keepdim=True)
    world = torch.cat([vel[:, None, :], axis[:, None, :], c1 - pos[:, None, :], c2 - c1], 1)  # [N, 10, 3]
    body = world @ rot  # each row v^T R_WB = (R_WB^T v)^T: the vector in the body frame
    up = rot[:, 2, :]  # R_WB^T e_z: the third row of R_WB
    return torch.cat([up, body[:, 1], body[:, 0], omega, prev_action, body[:, 2:].reshape(n, 24)], -1)
