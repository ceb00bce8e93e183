"""The deterministic policy as one module: raw state observation -> action in [-1, 1]^4.

The observation has 40 values (16 + 12 per gate observed: env.gates_observed, 2 by default).

It does exactly what evaluation does with a checkpoint: `RunningNorm` (subtract the mean,
divide by sqrt(var + eps), clip to +-clip), the actor MLP's output (the Gaussian's mean),
then the clamp to [-1, 1] that `RacingEnv.step` applies before mapping to thrust and rates.
"""
from __future__ import annotations

import copy

import torch
from torch import nn

from agileflight.rl.ppo import PPO


class DeployedPolicy(nn.Module):
    """obs [batch, obs_dim] float32 -> action [batch, 4] in [-1, 1]; a wrong shape is a ValueError."""

    def __init__(self, net: nn.Sequential, mean: torch.Tensor, std: torch.Tensor, clip: float) -> None:
        super().__init__()
        self.net = net
        self.obs_dim: int = int(mean.numel())
        self.clip: float = float(clip)
        # float32 copies of the normalizer, cast after the float64 sqrt as RunningNorm does
        self.register_buffer("mean", mean.to(torch.float32).reshape(-1).clone())
        self.register_buffer("std", std.to(torch.float32).reshape(-1).clone())

    @classmethod
    def from_ppo(cls, ppo: PPO) -> "DeployedPolicy":
        if ppo.vision:
            raise ValueError("export takes the state policy (the state observation only): a CNN actor also needs its images")
        if ppo.recurrent:
            raise ValueError("export takes a feed-forward policy: an LSTM actor also needs its recurrent state")
        norm = ppo.norm
        std = torch.sqrt(norm.var.cpu() + norm.eps)
        module = cls(copy.deepcopy(ppo.actor.net).cpu(), norm.mean.cpu(), std, norm.clip)
        return module.eval()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if obs.dim() != 2 or obs.shape[1] != self.obs_dim:
            raise ValueError(f"observation: expected shape [batch, {self.obs_dim}], got {list(obs.shape)}")
        x = ((obs.to(torch.float32) - self.mean) / self.std).clamp(-self.clip, self.clip)
        return self.net(x).clamp(-1.0, 1.0)
