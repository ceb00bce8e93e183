"""The vision-based (VB) column of the paper's reward: keep the next gate in the camera's view.

Appendix "Reward Structure", VB rows:

  r_prog = lambda_prog (max(d_{t-1} - d_t, 0) rho_t + min(d_{t-1} - d_t, 0))
  r_pass = lambda_pass - lambda_error e_t     (when the gate is passed)

d_t is the distance to the next gate's centre. rho_t in [0, 1] is the view-quality factor,
"the dot product between the normalized direction of the camera and the normalized normal to
the gate plane": here the camera's optical axis in the world (the body x axis pitched up by
the camera's tilt, agileflight/render/camera.py) against the pass direction of the gate that
was next before the step, clipped at 0. Approaching that gate pays only as much as the
camera faces it, moving away costs in full: flying sideways or backwards to it earns nothing.
Gates are vertical, so their normal is horizontal: with the default 30 degree up-tilt a level
drone scores rho = cos 30 = 0.87, one pitched 30 degrees forward (accelerating) scores 1.

e_t is the traversal error in metres (the distance of the crossing point from the gate's
centre, agileflight/sim/gates.py), not divided by w_g: the paper normalizes it only in the
SB formula. The table lists lambda_error as -1.0, a penalty like the table's other negative
weights, so the term is added: lambda_pass + lambda_error e_t = 4 - e_t for the 1.5 m gates
(e_t < 0.75 m), where reading the formula's minus sign literally would reward inaccuracy.
"""
from __future__ import annotations

import torch

from agileflight.envs.reward import RewardConfig, StepOutcome, penalty_terms
from agileflight.render.camera import quat_to_rotation


def view_quality(quat: torch.Tensor, gate_yaw: torch.Tensor, tilt_deg: float) -> torch.Tensor:
    """rho [N] in [0, 1]: the camera's optical axis (world) against the gate's pass direction.

    quat [N, 4] ([w, x, y, z], R_WB), gate_yaw [N]: the yaw of the gate's pass direction.
    """
    t = torch.deg2rad(torch.tensor(tilt_deg, dtype=torch.float32, device=quat.device))
    axis_body = torch.stack([torch.cos(t), torch.zeros_like(t), torch.sin(t)])  # x forward, z up
    axis = quat_to_rotation(quat) @ axis_body  # [N, 3], unit: a rotation of a unit vector
    normal = torch.stack([torch.cos(gate_yaw), torch.sin(gate_yaw)], -1)
    return (axis[:, :2] * normal).sum(-1).clamp(0.0, 1.0)


def vision_reward_terms(cfg: RewardConfig, step: StepOutcome, rho: torch.Tensor) -> dict[str, torch.Tensor]:
    """Each VB reward term per drone [N] (the same names as the SB terms); their sum is the reward.

    rho: [N] view_quality of the gate that was next before the step, seen after it.
    """
    approach = step.dist_before - step.dist_after
    return {
        "progress": cfg.progress * (approach.clamp(min=0.0) * rho + approach.clamp(max=0.0)),
        "gate_pass": torch.where(step.passed, cfg.gate_pass + cfg.error * step.error, torch.zeros_like(step.error)),
        **penalty_terms(cfg, step),
    }
