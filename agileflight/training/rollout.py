"""One rollout from every slot with the current policy, and the statistics of finished episodes."""
from __future__ import annotations

import numpy as np
import torch

from agileflight.envs.racing import RacingEnv
from agileflight.rl.ppo import PPO, Rollout


def training_score(ep: dict) -> float | None:
    """What best.pt keeps, over a window of training episodes (EpisodeStats.summary()):
    success rate x 1/mean lap, plus 1e-3 per gate so that runs without laps still rank."""
    if not ep["episodes"]:
        return None
    lap = ep["lap_time_mean"]
    return ep["success_rate"] * (1.0 / lap if lap == lap else 0.0) + 1e-3 * ep["ep_gates"]


class EpisodeStats:
    """Aggregates finished episodes between two log lines."""

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        self.returns, self.gates, self.laps, self.best, self.crashed, self.success = [], [], [], [], [], []
        self.terms: dict[str, list] = {}

    def add(self, info: dict, terminated: torch.Tensor) -> None:
        done = info["done"]
        if not bool(done.any()):
            return
        idx = done.nonzero().flatten()
        crashed = terminated[idx]
        laps = info["ep_laps"][idx]
        self.returns += info["ep_return"][idx].tolist()
        self.gates += info["ep_gates"][idx].tolist()
        self.laps += laps.tolist()
        self.crashed += crashed.tolist()
        self.success += ((laps >= 1) & ~crashed).tolist()
        best = info["ep_best_lap"][idx]
        self.best += best[torch.isfinite(best)].tolist()
        for k, v in info.get("ep_terms", {}).items():
            self.terms.setdefault(k, []).extend(v.tolist())

    def add_arrays(self, ep) -> None:
        """Finished episodes as a rollout message carries them (agileflight.cluster.wire's
        episode arrays: ep_return, ep_gates, ep_laps, ep_crashed, ep_success, lap_times)."""
        self.returns += ep["ep_return"].tolist()
        self.gates += ep["ep_gates"].tolist()
        self.laps += ep["ep_laps"].tolist()
        self.crashed += ep["ep_crashed"].tolist()
        self.success += ep["ep_success"].tolist()
        self.best += ep["lap_times"].tolist()

    def summary(self) -> dict:
        def mean(x):
            return float(np.mean(x)) if x else float("nan")
        return {"episodes": len(self.returns), "ep_return": mean(self.returns), "ep_gates": mean(self.gates),
                "ep_laps": mean(self.laps), "crash_rate": mean(self.crashed), "success_rate": mean(self.success),
                "lap_time_best": float(min(self.best)) if self.best else float("nan"), "lap_time_mean": mean(self.best),
                **{f"reward_{k}": mean(v) for k, v in self.terms.items()}}


def collect(env: RacingEnv, ppo: PPO, obs: torch.Tensor, steps: int, stats: EpisodeStats,
            memory: tuple | None = None, on_step=None):
    """One rollout of `steps` from every slot with the current policy.

    A recurrent actor carries `memory` = (state, starts) from one rollout to the next: its
    (h, c) and which slots begin a new episode at the next step. `on_step(info, terminated)`
    sees every step (EaP evaluates its layouts on them). A CNN actor acts on the env's images
    too, and the rollout keeps them (uint8). Returns (rollout, obs, memory)."""
    n, d = obs.shape
    buf_obs = torch.empty(steps, n, d)
    buf_act = torch.empty(steps, n, 4)
    buf_logp = torch.empty(steps, n)
    buf_rew = torch.empty(steps, n)
    buf_term = torch.empty(steps, n, dtype=torch.bool)
    buf_trunc = torch.empty(steps, n, dtype=torch.bool)
    trunc_t, trunc_n, trunc_obs = [], [], []
    if ppo.recurrent:
        state, starts = memory
        hidden0 = (state[0].clone(), state[1].clone())
        buf_starts = torch.empty(steps, n, dtype=torch.bool)
    buf_img = None
    if ppo.vision:
        if env.image is None:
            raise ValueError("a CNN actor needs env.observation: vision (the env renders no images)")
        buf_img = torch.empty(steps, *env.image.shape, dtype=torch.uint8)
    for t in range(steps):
        if ppo.recurrent:
            buf_starts[t] = starts
            a, logp, state = ppo.act_recurrent(obs, state, starts)
        else:
            a, logp = ppo.act(obs, images=env.image)
        if buf_img is not None:
            buf_img[t] = env.image
        buf_obs[t], buf_act[t], buf_logp[t] = obs, a, logp
        obs, r, term, trunc, info = env.step(a)
        buf_rew[t], buf_term[t], buf_trunc[t] = r, term, trunc
        if ppo.recurrent:
            starts = info["done"].clone()  # the env has reset these slots: new episodes
        if bool(trunc.any()):
            ids = trunc.nonzero().flatten()
            trunc_t.append(torch.full_like(ids, t))
            trunc_n.append(ids)
            trunc_obs.append(info["final_obs"][ids])
        if on_step is not None:
            on_step(info, term)
        stats.add(info, term)
    cat = lambda xs, empty: torch.cat(xs) if xs else empty  # noqa: E731
    roll = Rollout(buf_obs, buf_act, buf_logp, buf_rew, buf_term, buf_trunc, obs.clone(),
                   cat(trunc_t, torch.zeros(0, dtype=torch.long)), cat(trunc_n, torch.zeros(0, dtype=torch.long)),
                   cat(trunc_obs, torch.zeros(0, d)), ppo.version,
                   hidden=hidden0 if ppo.recurrent else None, starts=buf_starts if ppo.recurrent else None,
                   images=buf_img)
    return roll, obs, ((state, starts) if ppo.recurrent else None)
