"""Running mean and variance of observations (parallel Welford / Chan et al. update)."""
from __future__ import annotations

import torch


class RunningNorm:
    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8, device="cpu") -> None:
        self.mean = torch.zeros(dim, dtype=torch.float64, device=device)
        self.var = torch.ones(dim, dtype=torch.float64, device=device)
        self.count = eps
        self.clip = clip
        self.eps = eps

    def update(self, x: torch.Tensor) -> None:
        """Fold a batch [..., dim] into the statistics."""
        x = x.reshape(-1, x.shape[-1]).to(torch.float64)
        n = x.shape[0]
        if n == 0:
            return
        b_mean = x.mean(0)
        b_var = x.var(0, unbiased=False)
        delta = b_mean - self.mean
        tot = self.count + n
        self.mean = self.mean + delta * n / tot
        m2 = self.var * self.count + b_var * n + delta.pow(2) * self.count * n / tot
        self.var = m2 / tot
        self.count = tot

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        mean = self.mean.to(x.dtype)
        std = torch.sqrt(self.var + self.eps).to(x.dtype)
        return ((x - mean) / std).clamp(-self.clip, self.clip)

    def state_dict(self) -> dict:
        return {"mean": self.mean.clone().cpu(), "var": self.var.clone().cpu(), "count": float(self.count), "clip": self.clip}

    def load_state_dict(self, d: dict) -> None:
        dev = self.mean.device
        self.mean = torch.as_tensor(d["mean"], dtype=torch.float64).to(dev).clone()
        self.var = torch.as_tensor(d["var"], dtype=torch.float64).to(dev).clone()
        self.count = float(d["count"])
        self.clip = float(d.get("clip", self.clip))
