"""Environment as Policy (EaP; Wang, Xing, Messikommer, Scaramuzza, arXiv 2410.22308), the
paper's baseline: a second RL policy shapes the racing policy's training tracks.

Every `every` iterations of the racing policy, the environment policy looks at each parallel
environment (its gate layout and the racing policy's results on it) and moves that
environment's gates (bounded moves, kept flyable: eap_layout.py). Its reward for a move is
the ranking reward of the environment it made (eap_eval.py), known one period later, after
the racing policy has trained on it. The two policies are updated in alternation: the racing
policy every iteration with the layouts fixed, the environment policy at the period's end
with the racing policy fixed, then it moves the gates again.

Our choices where EaP's public text is silent are in docs/eap.md. The environment policy is
a Gaussian MLP over [-1, 1]^(max_gates x 4), trained as a one-step (bandit) problem with
PPO's clipped surrogate: advantage = reward less the mean over environments, no critic.

`EaP` has the trainer-facing interface of `TaskSet` (`initial_tracks`, `current_tracks`,
`step`, `stats`, `state_dict`, `load_state_dict`, `close`) plus `record(info, terminated)`,
which the rollout calls after every env step to gather the per-environment results.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import torch
from torch import nn

from agileflight.config import require
from agileflight.curriculum.eap_eval import EnvEvaluation, SlotOutcomes, difficulty_quantiles, ranking_reward
from agileflight.curriculum.eap_layout import (
    FEATURES_PER_GATE, LAP_TIME_SCALE, MOVE_DIM, MoveLimits, apply_move, layout_features,
)
from agileflight.rl.networks import mlp
from agileflight.rl.ppo import clipped_surrogate
from agileflight.tracks.track import Track
from agileflight.tracks.validate import CheckConfig, default_check_config
from agileflight.curriculum.events import append_event

EVAL_FEATURES = 5  # success, progress, crash, LAP_TIME_SCALE / lap time, difficulty quantile


@dataclass
class EaPConfig:
    every: int = 10                  # racing-policy iterations per environment-policy step (EaP's N)
    move_position: float = 0.5       # [m] largest x and y move of a gate per step
    move_altitude: float = 0.25      # [m] largest z move of a gate per step
    move_yaw: float = 0.2618         # [rad] largest turn of a gate per step (15 deg)
    max_offset: float = 3.0          # [m] per axis: how far a gate may drift from its base layout
    backtrack: int = 3               # halvings of a move that fails the flyability checks before rejecting it
    target_rank: float = 0.5         # difficulty quantile paid most (0 easiest, 1 hardest)
    hidden: list[int] = field(default_factory=lambda: [64, 64])  # environment policy MLP
    init_std: float = 0.5            # initial std of its actions (units of the move bounds)
    lr: float = 3e-4
    epochs: int = 4                  # passes over each batch of N environments
    clip: float = 0.2
    max_grad_norm: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        require(self.every >= 1, "every", "must be >= 1")
        for f in ("move_position", "move_altitude", "move_yaw", "max_offset"):
            require(getattr(self, f) >= 0, f, "must be >= 0")
        require(self.backtrack >= 0, "backtrack", "must be >= 0")
        require(0.0 <= self.target_rank <= 1.0, "target_rank", "must be in [0, 1]")
        require(self.init_std > 0 and self.lr > 0, "init_std", "init_std and lr must be positive")
        require(self.epochs >= 1, "epochs", "must be >= 1")
        require(all(h > 0 for h in self.hidden), "hidden", "sizes must be positive")

    @property
    def limits(self) -> MoveLimits:
        return MoveLimits(self.move_position, self.move_altitude, self.move_yaw, self.max_offset, self.backtrack)


class EnvironmentPolicy(nn.Module):
    """Gaussian policy over gate moves; `update` is one-step PPO with a mean-reward baseline."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: EaPConfig):
        super().__init__()
        self.cfg = cfg
        self.net = mlp(obs_dim, cfg.hidden, act_dim, "tanh", 0.01)  # starts near "no move"
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(cfg.init_std)))
        self.optimizer = torch.optim.Adam(self.parameters(), lr=cfg.lr, eps=1e-5)

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
        mean = self.net(obs)
        return torch.distributions.Normal(mean, self.log_std.exp().expand_as(mean))

    @torch.no_grad()
    def act(self, obs: torch.Tensor, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
        dist = self.distribution(obs)
        a = dist.mean + dist.stddev * torch.randn(dist.mean.shape, generator=gen)
        return a, dist.log_prob(a).sum(-1)

    def update(self, obs: torch.Tensor, act: torch.Tensor, logp_old: torch.Tensor, reward: torch.Tensor) -> dict:
        adv = reward - reward.mean()
        if len(adv) > 1:
            adv = adv / (adv.std() + 1e-8)
        for _ in range(self.cfg.epochs):
            log_ratio = self.distribution(obs).log_prob(act).sum(-1) - logp_old
            loss = clipped_surrogate(log_ratio.exp(), adv, self.cfg.clip)
            self.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            nn.utils.clip_grad_norm_(self.parameters(), self.cfg.max_grad_norm)
            self.optimizer.step()
        with torch.no_grad():
            kl = float(((log_ratio.exp() - 1) - log_ratio).mean())
        return {"loss": float(loss.detach()), "approx_kl": kl, "std": float(self.log_std.detach().exp().mean())}


class EaP:
    """The gate layouts of N parallel environments, shaped by the environment policy.

    base_tracks[i] is environment i's starting layout (the moves never add or remove gates);
    max_gates is the observation's width (the env's EnvConfig.max_gates)."""

    def __init__(self, cfg: EaPConfig, base_tracks: Sequence[Track], max_gates: int,
                 checks: CheckConfig | None = None, log_path: str | Path | None = None) -> None:
        if not base_tracks:
            raise ValueError("EaP needs at least one environment")
        widest = max(t.num_gates for t in base_tracks)
        if widest > max_gates:
            raise ValueError(f"a base track has {widest} gates, more than max_gates={max_gates}")
        self.cfg = cfg
        self.limits = cfg.limits
        self.checks = checks if checks is not None else default_check_config()
        self.max_gates = int(max_gates)
        self.base = list(base_tracks)
        self.layouts = list(base_tracks)
        self.log_path = None if log_path is None else Path(log_path)
        self.obs_dim = self.max_gates * FEATURES_PER_GATE + EVAL_FEATURES
        self.act_dim = self.max_gates * MOVE_DIM
        with torch.random.fork_rng():
            torch.manual_seed(cfg.seed)  # the environment policy's init, without touching the trainer's RNG
            self.policy = EnvironmentPolicy(self.obs_dim, self.act_dim, cfg)
        self.gen = torch.Generator().manual_seed(cfg.seed + 1)
        self.outcomes = SlotOutcomes(np.array([t.num_gates for t in self.base]))
        self.pending: dict | None = None  # the last step's (obs, act, logp), paid at the next step
        self.iteration = 0
        self.eap_steps = 0
        self.eap_updates = 0
        self.moves = {"applied": 0, "halved": 0, "rejected": 0}
        self.last: dict = {}

    # -- the schedule ---------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        return len(self.layouts)

    def due(self, iteration: int) -> bool:
        """True at the iterations that end a period: the environment policy's turn."""
        return (int(iteration) + 1) % self.cfg.every == 0

    def current_tracks(self) -> dict[int, Track]:
        return dict(enumerate(self.layouts))

    def initial_tracks(self) -> list[Track]:
        return list(self.layouts)

    def record(self, info: dict, terminated: torch.Tensor) -> None:
        """After every env step of the training rollouts: gathers each environment's results."""
        self.outcomes.add(info, terminated)

    def step(self, iteration: int, slot_returns=None, task_ids=None,
             evaluation: EnvEvaluation | None = None, crash_rates=None) -> dict[int, Track]:
        """At a due iteration: pay the last moves with the ranking reward of the results since
        (`evaluation`, or those gathered by `record`), update the environment policy, then move
        the gates. Returns {slot: new layout} for the environments whose layout changed. The
        returns and crash_rates are not used: the ranking reward is what moves the gates."""
        self.iteration = int(iteration)
        if not self.due(iteration):
            return {}
        ev = evaluation if evaluation is not None else self.outcomes.result()
        if len(ev) != self.capacity:
            raise ValueError(f"evaluation: expected {self.capacity} environments, got {len(ev)}")
        self.outcomes.clear()
        q = difficulty_quantiles(ev)
        reward = ranking_reward(q, self.cfg.target_rank)
        upd = {}
        if self.pending is not None:
            upd = self.policy.update(self.pending["obs"], self.pending["act"], self.pending["logp"],
                                     torch.as_tensor(reward, dtype=torch.float32))
            self.eap_updates += 1
        obs = self.observe(ev, q)
        act, logp = self.policy.act(obs, self.gen)
        self.pending = {"obs": obs, "act": act, "logp": logp}
        changed = self._move(act.numpy().reshape(self.capacity, self.max_gates, MOVE_DIM))
        self.eap_steps += 1
        self.last = {"reward_mean": float(reward.mean()), "success_mean": float(ev.success.mean()),
                     "progress_mean": float(ev.progress.mean()), "moved": len(changed), **upd}
        self._log({"event": "eap", "iteration": self.iteration, "eap_step": self.eap_steps, **self.last})
        return {i: self.layouts[i] for i in changed}

    def observe(self, ev: EnvEvaluation, quantiles: np.ndarray) -> torch.Tensor:
        """[N, obs_dim]: each environment's layout features and the racing policy's results."""
        lap = np.where(np.isfinite(ev.lap_time) & (ev.lap_time > 0), LAP_TIME_SCALE / np.maximum(ev.lap_time, 1e-9), 0.0)
        rows = [np.concatenate([layout_features(t, b, self.max_gates, self.limits),
                                [ev.success[i], ev.progress[i], ev.crash[i], lap[i], quantiles[i]]])
                for i, (t, b) in enumerate(zip(self.layouts, self.base))]
        return torch.as_tensor(np.stack(rows), dtype=torch.float32)

    def _move(self, actions: np.ndarray) -> list[int]:
        changed = []
        for i, (t, b) in enumerate(zip(self.layouts, self.base)):
            new, frac = apply_move(t, b, actions[i], self.limits, self.checks)
            if frac == 0.0:
                self.moves["rejected"] += 1
                continue
            self.moves["applied" if frac == 1.0 else "halved"] += 1
            self.layouts[i] = new
            changed.append(i)
        return changed

    # -- what the trainer logs and saves --------------------------------------------------------
    def stats(self) -> dict:
        return {"iteration": self.iteration, "active_slots": self.capacity, "free_slots": 0,
                "switches": self.moves["applied"] + self.moves["halved"], "tasks_seen": self.capacity,
                "tracks_generated": 0, "p_switch": {"mean": None, "min": None, "max": None},
                "eap_steps": self.eap_steps, "eap_updates": self.eap_updates, "moves": dict(self.moves),
                "last": dict(self.last)}

    def state_dict(self) -> dict:
        return {
            "version": 1, "kind": "eap", "base": [t.key(3) for t in self.base],
            "layouts": [{"positions": t.positions.tolist(), "yaws": t.yaws.tolist(),
                         "start_position": t.start_position.tolist(), "start_yaw": t.start_yaw} for t in self.layouts],
            "policy": {k: v.detach().clone() for k, v in self.policy.state_dict().items()},
            "optimizer": self.policy.optimizer.state_dict(), "rng": self.gen.get_state(),
            "pending": None if self.pending is None else {k: v.clone() for k, v in self.pending.items()},
            "outcomes": self.outcomes.state_dict(), "iteration": self.iteration, "eap_steps": self.eap_steps,
            "eap_updates": self.eap_updates, "moves": dict(self.moves), "last": dict(self.last),
        }

    def load_state_dict(self, state: Mapping) -> None:
        """Resume: the base layouts must be the same (the trainer rebuilds them from its config)."""
        if state.get("kind") != "eap" or state.get("version") != 1:
            raise ValueError(f"state is for a {state.get('kind', 'task set')!r} curriculum, not EaP (version 1)")
        if [tuple(k) for k in state["base"]] != [t.key(3) for t in self.base]:
            raise ValueError("state is for other base layouts than this EaP's")
        self.layouts = [self._layout(b, d) for b, d in zip(self.base, state["layouts"])]
        self.policy.load_state_dict(state["policy"])
        self.policy.optimizer.load_state_dict(state["optimizer"])
        self.gen.set_state(state["rng"])
        self.pending = None if state["pending"] is None else {k: v.clone() for k, v in state["pending"].items()}
        self.outcomes.load_state_dict(state["outcomes"])
        self.iteration = int(state["iteration"])
        self.eap_steps = int(state["eap_steps"])
        self.eap_updates = int(state["eap_updates"])
        self.moves = dict(state["moves"])
        self.last = dict(state["last"])

    def close(self) -> None:
        pass

    @staticmethod
    def _layout(base: Track, d: Mapping) -> Track:
        t = Track(name=base.name, positions=d["positions"], yaws=d["yaws"], gate_size=base.gate_size,
                  bounds=base.bounds, start_position=d["start_position"], start_yaw=d["start_yaw"],
                  spline=None, source=base.source, meta=dict(base.meta))
        unmoved = (np.array_equal(t.positions, base.positions) and np.array_equal(t.yaws, base.yaws)
                   and np.array_equal(t.start_position, base.start_position) and t.start_yaw == base.start_yaw)
        return base if unmoved else t  # an unmoved layout keeps its base's spline

    def _log(self, record: dict) -> None:
        append_event(self.log_path, record)
