"""The paper's reward (appendix "Reward Structure", state-based column), term by term."""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from agileflight.config import require


@dataclass
class RewardConfig:
    progress: float = 1.0  # lambda_prog: per metre of approach to the next gate centre
    gate_pass: float = 1.0  # lambda_pass: times (1 - e / w_g), w_g half the gate width
    crash: float = -4.0  # lambda_crash
    body_rate: float = -0.001  # lambda_rate: times ||w_xy / w_max_xy||^2
    diff_thrust: float = -0.0001  # lambda_diff,thrust
    diff_xy: float = -0.0002  # lambda_diff,xy
    diff_z: float = -0.0002  # lambda_diff,z
    linear: float = 0.01  # lambda_linear: weight of |da| beside da^2
    lowpass_hz: float = 6.0  # cutoff of the action low-pass filter

    def __post_init__(self) -> None:
        require(self.lowpass_hz > 0, "lowpass_hz", f"must be positive, got {self.lowpass_hz}")

    def lowpass_gain(self, dt: float) -> float:
        """Gain b of the discrete first-order filter f <- f + b (a - f) at step dt."""
        return 1.0 - math.exp(-2.0 * math.pi * self.lowpass_hz * dt)


TERMS = ("progress", "gate_pass", "crash", "body_rate", "command")


def reward_terms(
    cfg: RewardConfig,
    dist_before: torch.Tensor,
    dist_after: torch.Tensor,
    passed: torch.Tensor,
    error: torch.Tensor,
    half_size: torch.Tensor,
    crashed: torch.Tensor,
    omega: torch.Tensor,
    max_rates: torch.Tensor,
    action: torch.Tensor,
    action_filtered: torch.Tensor,
) -> dict[str, torch.Tensor]:
    """Each reward term per drone [N]; their sum is the reward.

    dist_before/after: distance to the centre of the gate that was next before the step.
    action, action_filtered: in [-1, 1]^4, so the maximum action magnitude is 1.
    """
    da = action - action_filtered
    cmd = cfg.linear * da.abs() + da * da
    return {
        "progress": cfg.progress * (dist_before - dist_after),
        "gate_pass": torch.where(passed, cfg.gate_pass * (1.0 - error / half_size), torch.zeros_like(error)),
        "crash": cfg.crash * crashed.to(dist_after.dtype),
        "body_rate": cfg.body_rate * ((omega[:, :2] / max_rates[:2]) ** 2).sum(-1),
        "command": cfg.diff_thrust * cmd[:, 0] + cfg.diff_xy * cmd[:, 1:3].sum(-1) + cfg.diff_z * cmd[:, 3],
    }
