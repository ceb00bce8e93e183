"""Quadrotor model parameters: the YAML config, and its batched tensor form.

`QuadConfig` is what a YAML file in configs/quads/ holds. `QuadParams` is the same model as
tensors, one row per drone, so that every drone in a batch can carry its own randomized mass,
inertia, thrust and drag.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import torch

from agileflight.config import ConfigError, config_path, load, require


@dataclass
class QuadConfig:
    """A quadrotor model; the physical parameters have no defaults, so a YAML must give them."""

    mass: float  # kg
    arm_x: float  # rotor x offset [m]
    arm_y: float  # rotor y offset [m]
    inertia: tuple[float, float, float]  # diagonal [kg m^2]
    thrust_max: float  # per motor [N]
    motor_tau: float  # first-order motor time constant [s]
    kappa: float  # yaw torque per unit thrust [Nm/N]
    drag: tuple[float, float, float]  # linear body drag [N s/m]
    rate_gain: tuple[float, float, float]  # body-rate P gains K
    max_rates: tuple[float, float, float]  # action scale for body rates [rad/s]
    thrust_min: float = 0.0
    radius: float = 0.15  # collision sphere [m]
    name: str = "quad"

    def __post_init__(self) -> None:
        require(self.mass > 0, "mass", f"must be positive, got {self.mass}")
        require(self.arm_x > 0 and self.arm_y > 0, "arm_x/arm_y", "must be positive")
        require(all(i > 0 for i in self.inertia), "inertia", f"must be positive, got {self.inertia}")
        require(self.thrust_min >= 0, "thrust_min", f"must be >= 0, got {self.thrust_min}")
        require(
            self.thrust_max > self.thrust_min, "thrust_max", f"must exceed thrust_min, got {self.thrust_max}"
        )
        require(
            4 * self.thrust_max > self.mass * 9.81,
            "thrust_max",
            f"4 x {self.thrust_max} N cannot lift {self.mass} kg",
        )
        require(self.motor_tau >= 0, "motor_tau", f"must be >= 0, got {self.motor_tau}")
        require(self.kappa > 0, "kappa", f"must be positive, got {self.kappa}")
        require(all(d >= 0 for d in self.drag), "drag", f"must be >= 0, got {self.drag}")
        require(all(k > 0 for k in self.rate_gain), "rate_gain", f"must be positive, got {self.rate_gain}")
        require(all(r > 0 for r in self.max_rates), "max_rates", f"must be positive, got {self.max_rates}")
        require(self.radius >= 0, "radius", f"must be >= 0, got {self.radius}")


@dataclass
class Randomization:
    """Per-drone domain randomization: each factor f draws a scale uniform in [1-f, 1+f]."""

    mass: float = 0.0
    inertia: float = 0.0
    thrust: float = 0.0
    drag: float = 0.0

    def __post_init__(self) -> None:
        for k in ("mass", "inertia", "thrust", "drag"):
            v = getattr(self, k)
            require(0.0 <= v < 1.0, k, f"randomization fraction must be in [0, 1), got {v}")


def load_quad(name_or_path: str | Path = "uzh_racing") -> QuadConfig:
    """A quad model by name (configs/quads/<name>.yaml) or by path."""
    p = Path(name_or_path)
    if not p.suffix:
        p = config_path("quads", f"{name_or_path}.yaml")
        if not p.is_file():
            raise ConfigError(f"quad model {name_or_path!r}: no file {p}")
    return load(QuadConfig, p)


def mixer_matrix(cfg: QuadConfig) -> torch.Tensor:
    """A with [T, tau_x, tau_y, tau_z] = A f for an X frame.

    Rotors: 0 front-right, 1 rear-left, 2 rear-right, 3 front-left. Diagonal pairs spin the
    same way; rotors 0 and 1 make a +z yaw reaction torque (kappa f), 2 and 3 make -z.
    """
    x, y, k = cfg.arm_x, cfg.arm_y, cfg.kappa
    pos = [(x, -y), (-x, y), (-x, -y), (x, y)]
    spin = [1.0, 1.0, -1.0, -1.0]
    rows = [
        [1.0] * 4,
        [py for _, py in pos],  # tau_x = y f
        [-px for px, _ in pos],  # tau_y = -x f
        [s * k for s in spin],
    ]
    return torch.tensor(rows, dtype=torch.float64)


@dataclass
class QuadParams:
    """A batch of quad models as tensors ([N] or [N, 3] per drone; mixing shared)."""

    mass: torch.Tensor  # [N]
    inertia: torch.Tensor  # [N, 3]
    thrust_min: torch.Tensor  # [N]
    thrust_max: torch.Tensor  # [N]
    drag: torch.Tensor  # [N, 3]
    rate_gain: torch.Tensor  # [3]
    max_rates: torch.Tensor  # [3]
    mix: torch.Tensor  # [4, 4]  A
    unmix: torch.Tensor  # [4, 4]  A^-1
    motor_tau: float
    radius: float
    cfg: QuadConfig = field(repr=False, default_factory=QuadConfig)

    @property
    def num(self) -> int:
        return self.mass.shape[0]

    @property
    def device(self) -> torch.device:
        return self.mass.device

    @staticmethod
    def build(
        cfg: QuadConfig,
        num: int,
        device: str | torch.device = "cpu",
        randomization: Randomization | None = None,
        generator: torch.Generator | None = None,
    ) -> "QuadParams":
        dev = torch.device(device)
        f32 = dict(dtype=torch.float32, device=dev)

        def scale(frac: float, shape) -> torch.Tensor:
            if frac <= 0:
                return torch.ones(shape, **f32)
            u = torch.rand(shape, generator=generator, dtype=torch.float32).to(dev)
            return 1.0 + frac * (2.0 * u - 1.0)

        r = randomization or Randomization()
        A = mixer_matrix(cfg)
        thrust_scale = scale(r.thrust, (num,))
        return QuadParams(
            mass=torch.full((num,), cfg.mass, **f32) * scale(r.mass, (num,)),
            inertia=torch.tensor(cfg.inertia, **f32).expand(num, 3) * scale(r.inertia, (num, 1)),
            thrust_min=torch.full((num,), cfg.thrust_min, **f32) * thrust_scale,
            thrust_max=torch.full((num,), cfg.thrust_max, **f32) * thrust_scale,
            drag=torch.tensor(cfg.drag, **f32).expand(num, 3) * scale(r.drag, (num, 1)),
            rate_gain=torch.tensor(cfg.rate_gain, **f32),
            max_rates=torch.tensor(cfg.max_rates, **f32),
            mix=A.to(**f32),
            unmix=torch.linalg.inv(A).to(**f32),
            motor_tau=cfg.motor_tau,
            radius=cfg.radius,
            cfg=cfg,
        )

    def hover_thrust(self) -> torch.Tensor:
        """[N] per-motor thrust that holds altitude."""
        return self.mass * 9.81 / 4.0

    def hover_command(self) -> torch.Tensor:
        """[N] the collective action in [-1, 1] (thrust_max at +1) that holds altitude."""
        return 2.0 * self.hover_thrust() / self.thrust_max - 1.0


def substeps_for(control_dt: float, max_substep: float) -> int:
    return max(1, math.ceil(control_dt / max_substep - 1e-9))
