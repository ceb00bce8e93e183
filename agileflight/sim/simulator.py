"""The batched simulator: a quad model, a state per drone, a step, and the world checks."""
from __future__ import annotations

from dataclasses import dataclass, field

import torch

from agileflight.config import require
from agileflight.sim.dynamics import QuadState, step, substep
from agileflight.sim.gates import GateEvents, GateGeometry, Gates, check_gates
from agileflight.sim.model import QuadConfig, QuadParams, Randomization, load_quad, substeps_for

_COMPILED: dict = {}


def compiled(fn):
    """`fn` compiled once per process (fuses a whole RK4 sub-step, or the gate checks, into few kernels)."""
    if fn.__name__ not in _COMPILED:
        _COMPILED[fn.__name__] = torch.compile(fn, dynamic=False)
    return _COMPILED[fn.__name__]


@dataclass
class SimConfig:
    quad: str = "uzh_racing"  # a name in configs/quads/ or a path to a YAML model
    control_dt: float = 0.02  # one policy action per control step [s]
    max_substep: float = 0.0025  # RK4 sub-steps are at most this long [s]
    randomization: Randomization = field(default_factory=Randomization)
    gate: GateGeometry = field(default_factory=GateGeometry)
    compile: bool = False  # torch.compile the sub-step (about 10 s once; ~7x faster on CPU)

    def __post_init__(self) -> None:
        require(self.control_dt > 0, "control_dt", f"must be positive, got {self.control_dt}")
        require(self.max_substep > 0, "max_substep", f"must be positive, got {self.max_substep}")


class Simulator:
    """N drones, each advanced by `step(cmd)`; `check(prev_pos, ...)` reports gates and crashes."""

    def __init__(
        self,
        cfg: SimConfig,
        num: int,
        device: str | torch.device = "cpu",
        seed: int = 0,
        quad: QuadConfig | None = None,
    ) -> None:
        self.cfg = cfg
        self.num = num
        self.device = torch.device(device)
        self.quad = quad or load_quad(cfg.quad)
        self.generator = torch.Generator().manual_seed(seed)
        self.params = QuadParams.build(self.quad, num, self.device, cfg.randomization, self.generator)
        self.substeps = substeps_for(cfg.control_dt, cfg.max_substep)
        self._substep = compiled(substep) if cfg.compile else substep
        self._check = compiled(check_gates) if cfg.compile else check_gates
        zeros = torch.zeros(num, device=self.device)
        self.state = QuadState.hover(torch.zeros(num, 3, device=self.device), zeros, self.params)

    def step(self, cmd: torch.Tensor) -> QuadState:
        """Advance all drones by one control step under `cmd` ([N, 4]: thrust N, rates rad/s)."""
        if cmd.shape != (self.num, 4):
            raise ValueError(f"command: expected shape ({self.num}, 4), got {tuple(cmd.shape)}")
        if not bool(torch.isfinite(cmd).all()):
            bad = (~torch.isfinite(cmd)).any(-1).nonzero().flatten()[:5].tolist()
            raise ValueError(f"command: NaN or infinite values for drones {bad}")
        self.state = step(self.state, cmd.to(self.device, torch.float32), self.params, self.cfg.control_dt, self.substeps, self._substep)
        return self.state

    def check(self, prev_pos: torch.Tensor, next_gate: torch.Tensor, gates: Gates) -> GateEvents:
        return self._check(prev_pos, self.state.pos, next_gate, gates, self.params.radius, self.cfg.gate)

    def reset(self, idx: torch.Tensor, pos: torch.Tensor, yaw: torch.Tensor) -> None:
        """Put drones `idx` at rest at `pos` with heading `yaw`, motors at hover."""
        sub = self.params_rows(idx)
        self.state.assign(idx, QuadState.hover(pos, yaw, sub))

    def params_rows(self, idx: torch.Tensor) -> QuadParams:
        p = self.params
        return QuadParams(
            p.mass[idx], p.inertia[idx], p.thrust_min[idx], p.thrust_max[idx], p.drag[idx],
            p.rate_gain, p.max_rates, p.mix, p.unmix, p.motor_tau, p.radius, p.cfg,
        )
