"""The paper's reward (appendix "Reward Structure"), term by term, for both of its columns.

`kind: state` is the state-based column (SB), `kind: vision` the vision-based one (VB): the
VB progress is weighted by how well the camera looks at the gate, its gate pass pays a
constant minus the traversal error, and its penalties are stronger. The VB terms live in
agileflight/envs/vision_reward.py; the crash, body-rate and command terms are the same
formulas in both columns, with the column's weights, and are computed here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import torch

from agileflight.config import require

# The appendix's table "Reward weights for state-based (SB) and vision-based (VB)
# controllers", row by row in the table's order:
#   lambda_prog, lambda_pass, lambda_error, lambda_crash, lambda_rate,
#   lambda_diff,thrust, lambda_diff,xy, lambda_diff,z, lambda_linear
# VB: 0.8, 4.0, -1.0, -4.0, -0.01, -0.05, -0.01, -0.01, 0.01. SB has no lambda_error (N/A):
# its gate pass scales with (1 - e / w_g) instead; 0 here, and unused by the state formula.
SB_WEIGHTS = {"progress": 1.0, "gate_pass": 1.0, "error": 0.0, "crash": -4.0, "body_rate": -0.001,
              "diff_thrust": -0.0001, "diff_xy": -0.0002, "diff_z": -0.0002, "linear": 0.01}
VB_WEIGHTS = {"progress": 0.8, "gate_pass": 4.0, "error": -1.0, "crash": -4.0, "body_rate": -0.01,
              "diff_thrust": -0.05, "diff_xy": -0.01, "diff_z": -0.01, "linear": 0.01}
KINDS = {"state": SB_WEIGHTS, "vision": VB_WEIGHTS}
PROGRESS_TARGETS = ("centre", "opening")


@dataclass
class RewardConfig:
    """Weights left out (None) take the column of `kind`; a weight given explicitly wins."""

    kind: str = "state"  # state (SB column) | vision (VB column and formulas)
    progress: float | None = None  # lambda_prog: per metre of approach to the next gate (progress_to)
    # what the progress term measures the approach to: "centre", the gate's centre (the paper);
    # "opening", the nearest point through which the drone may pass the gate cleanly (the
    # opening less the drone's radius and the frame clearance). Toward the centre, a pass e
    # metres off it earns e less progress, a bias toward the centre that costs the point-mass
    # lap on SplitS 0.38 s (models/st_splits/README.md); toward the opening every clean pass
    # has travelled the same distance. Not in the paper
    progress_to: str = "centre"
    gate_pass: float | None = None  # lambda_pass: SB times (1 - e / w_g); VB plus lambda_error e
    error: float | None = None  # lambda_error (VB only): per metre of traversal error e
    crash: float | None = None  # lambda_crash
    body_rate: float | None = None  # lambda_rate: times ||w_xy / w_max_xy||^2
    diff_thrust: float | None = None  # lambda_diff,thrust
    diff_xy: float | None = None  # lambda_diff,xy
    diff_z: float | None = None  # lambda_diff,z
    linear: float | None = None  # lambda_linear: weight of |da| beside da^2
    # per step while the next gate's centre is outside the camera's image (env.image.camera), in
    # either column; 0: off, as in the paper. For a state teacher of the vision student: the
    # student cannot follow a teacher that flies at gates it does not see
    view: float = 0.0
    lowpass_hz: float = 6.0  # cutoff of the action low-pass filter

    def __post_init__(self) -> None:
        require(self.kind in KINDS, "kind", f"unknown {self.kind!r} (known: {', '.join(KINDS)})")
        require(self.progress_to in PROGRESS_TARGETS, "progress_to",
                f"unknown {self.progress_to!r} (known: {', '.join(PROGRESS_TARGETS)})")
        require(self.lowpass_hz > 0, "lowpass_hz", f"must be positive, got {self.lowpass_hz}")
        require(self.view <= 0, "view", f"a penalty: must be <= 0, got {self.view}")
        for f in fields(self):
            if f.name in KINDS[self.kind] and getattr(self, f.name) is None:
                setattr(self, f.name, KINDS[self.kind][f.name])

    def lowpass_gain(self, dt: float) -> float:
        """Gain b of the discrete first-order filter f <- f + b (a - f) at step dt."""
        return 1.0 - math.exp(-2.0 * math.pi * self.lowpass_hz * dt)


TERMS = ("progress", "gate_pass", "crash", "body_rate", "command")


@dataclass
class StepOutcome:
    """What one control step did, per drone, as the reward terms read it (one set of named
    tensors instead of eleven positional ones that are easy to swap)."""

    dist_before: torch.Tensor  # [N] distance to the gate that was next before the step (progress_to)
    dist_after: torch.Tensor  # [N] the same distance after the step
    passed: torch.Tensor  # [N] bool: that gate was passed in this step
    error: torch.Tensor  # [N] traversal error [m] where passed
    crashed: torch.Tensor  # [N] bool
    omega: torch.Tensor  # [N, 3] body rates after the step
    max_rates: torch.Tensor  # [3] the drone's body-rate limits
    action: torch.Tensor  # [N, 4] in [-1, 1]
    action_filtered: torch.Tensor  # [N, 4] its low-pass filtered value


def penalty_terms(cfg: RewardConfig, step: StepOutcome) -> dict[str, torch.Tensor]:
    """The crash, body-rate and command terms [N] (one formula in both columns).

    action, action_filtered: in [-1, 1]^4, so the maximum action magnitude is 1.
    """
    da = step.action - step.action_filtered
    cmd = cfg.linear * da.abs() + da * da
    return {
        "crash": cfg.crash * step.crashed.to(step.omega.dtype),
        "body_rate": cfg.body_rate * ((step.omega[:, :2] / step.max_rates[:2]) ** 2).sum(-1),
        "command": cfg.diff_thrust * cmd[:, 0] + cfg.diff_xy * cmd[:, 1:3].sum(-1) + cfg.diff_z * cmd[:, 3],
    }


def reward_terms(cfg: RewardConfig, step: StepOutcome, half_size: torch.Tensor) -> dict[str, torch.Tensor]:
    """Each SB reward term per drone [N]; their sum is the reward. half_size: [N] of the gate."""
    return {
        "progress": cfg.progress * (step.dist_before - step.dist_after),
        "gate_pass": torch.where(step.passed, cfg.gate_pass * (1.0 - step.error / half_size), torch.zeros_like(step.error)),
        **penalty_terms(cfg, step),
    }
