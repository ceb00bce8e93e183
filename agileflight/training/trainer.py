"""The in-process trainer: collect, switch tracks, update; log, validate, checkpoint."""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import torch
import yaml

from agileflight.config import to_dict
from agileflight.envs.racing import RacingEnv, initial_action
from agileflight.eval.evaluate import make_ppo
from agileflight.metrics_log import MetricsLog
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.training.config import TrainConfig
from agileflight.training.rollout import EpisodeStats, collect, training_score
from agileflight.training.rundir import restore_run, run_checkpoint, start_run
from agileflight.training.stop import GracefulStop
from agileflight.training.tasks import make_taskset
from agileflight.training.validate import ValidationSchedule


def eta(seconds: float) -> str:
    """Time left as 2d03h, 1h05m or 4m12s."""
    s = max(int(seconds), 0)
    d, h, m = s // 86400, s // 3600 % 24, s // 60 % 60
    return f"{d}d{h:02d}h" if d else f"{h}h{m:02d}m" if h else f"{m}m{s % 60:02d}s"


class Trainer:
    def __init__(self, cfg: TrainConfig, runs_dir: str | Path = "runs", resume: bool = False, quiet: bool = False):
        self.cfg = cfg
        self.quiet = quiet
        self.dir, self.store, ckpt = start_run(cfg, runs_dir, resume)
        (self.dir / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))

        self.tasks = make_taskset(cfg, self.dir / "tasks.jsonl")
        self.env = RacingEnv(cfg.env, self.tasks.initial_tracks(), cfg.device, seed=cfg.seed)
        self.ppo = make_ppo(cfg.ppo, cfg.env, cfg.device, initial_action(cfg.env))
        self.env_steps = 0
        self.stopped = False  # by SIGTERM, before total_env_steps
        self.iteration = 0
        self.wall_before = 0.0
        self.best_metric = -math.inf
        self.validation = ValidationSchedule(cfg.validation, self.store, quiet)
        self.memory = None  # a recurrent actor's (state, episode-start mask) between rollouts
        self._env_restored = False
        if ckpt is not None:
            self._restore(ckpt)
        elif cfg.init_from:
            source = load_checkpoint(cfg.init_from)
            self.ppo.init_from(source["ppo"], source=f"init_from {cfg.init_from}", widen=cfg.init_from_widen)
            if cfg.init_from_std > 0:
                self.ppo.set_action_std(cfg.init_from_std)
            with open(self.dir / "metrics.jsonl", "a") as f:  # where this run's networks came from
                f.write(json.dumps({"iteration": 0, "env_steps": 0, "time": time.time(), "init_from": cfg.init_from,
                                    "init_from_env_steps": int(source.get("env_steps", 0))}) + "\n")

    # ------------------------------------------------------------------ state
    def checkpoint_payload(self) -> dict:
        return run_checkpoint("agileflight-train", self.ppo, self.cfg, self.env_steps, self.iteration,
                              self.wall_before + (time.time() - self._t0), tasks=self.tasks.state_dict(),
                              torch_rng=torch.get_rng_state(), env=self.env.state_dict(), memory=self.memory,
                              best_val=self.validation.best)

    def _restore(self, ckpt: dict) -> None:
        self.ppo.load_state_dict(ckpt["ppo"])
        self.env_steps, self.iteration, self.wall_before, self.validation.best = restore_run(ckpt, self.tasks, self.env)
        best = self.store.index.get("best_metric")
        self.best_metric = -math.inf if best is None else float(best)  # 0.0 is a score
        if "env" in ckpt:  # every episode continues where it stood (older checkpoints: restarted)
            self.memory = ckpt.get("memory")
            self._env_restored = True

    # ------------------------------------------------------------------ loop
    def train(self) -> dict:
        cfg = self.cfg
        self._t0 = time.time()
        obs = self.env.observation() if self._env_restored else self.env.reset()
        stats = EpisodeStats()
        if self.ppo.recurrent and not self._env_restored:  # every slot was just reset: zero state
            self.memory = (self.ppo.initial_state(cfg.num_envs), torch.ones(cfg.num_envs, dtype=torch.bool))
        self._env_restored = False
        on_step = getattr(self.tasks, "record", None)
        last_log, steps_at_log, t_log = time.time(), self.env_steps, time.time()
        t_collect = t_update = 0.0
        metrics = MetricsLog(self.dir, tensorboard=cfg.tensorboard)
        summary = {}
        stop = GracefulStop.install()  # SIGTERM: finish this iteration, save, return
        try:
            while self.env_steps < cfg.total_env_steps and not stop.requested:
                t0 = time.perf_counter()
                rollout, obs, self.memory = collect(self.env, self.ppo, obs, cfg.rollout_steps, stats, self.memory, on_step)
                self.env_steps += rollout.num_steps
                # Algorithm 1: per-slot switching on the cumulative rollout reward
                switched = self.tasks.step(self.iteration, rollout.rewards.sum(0).numpy(),
                                           crash_rates=rollout.crash_rates())
                if switched:
                    self.env.set_tracks(list(switched), list(switched.values()))
                    obs = self.env.observation()
                    if self.memory is not None:
                        self.memory[1][list(switched)] = True  # a new track is a new episode
                t1 = time.perf_counter()
                self.ppo.set_progress(self.env_steps / cfg.total_env_steps)
                upd = self.ppo.update(rollout, train_actor=self.iteration >= cfg.critic_warmup)
                t2 = time.perf_counter()
                t_collect += t1 - t0
                t_update += t2 - t1
                self.iteration += 1

                now = time.time()
                if now - last_log >= cfg.log_every_s or self.env_steps >= cfg.total_env_steps:
                    ep = stats.summary()
                    task = self.tasks.stats()
                    record = {"iteration": self.iteration, "env_steps": self.env_steps, "time": now,
                              "wall_s": round(self.wall_before + now - self._t0, 1),
                              "env_steps_per_s": (self.env_steps - steps_at_log) / (now - t_log),
                              "collect_frac": t_collect / max(t_collect + t_update, 1e-9),
                              **ep, **upd, "switches": task["switches"], "tasks_seen": task["tasks_seen"],
                              "tasks_alive": task["active_slots"], "p_switch_mean": task["p_switch"]["mean"],
                              "p_switch_min": task["p_switch"]["min"], "p_switch_max": task["p_switch"]["max"]}
                    metrics.write(record)
                    summary = record
                    if not self.quiet:
                        self._print(record)
                    metric = training_score(ep)
                    stats.clear()
                    last_log, steps_at_log, t_log = now, self.env_steps, now
                    t_collect = t_update = 0.0
                    if metric is not None and metric > self.best_metric:
                        self.best_metric = metric
                        self._best_pending = True
                if self.validation.due(self.iteration):
                    self.validation.run(self.ppo, cfg.env, self.iteration, self.env_steps, metrics,
                                        self.checkpoint_payload)
                if cfg.snapshot_every and self.env_steps // cfg.snapshot_every > (self.env_steps - rollout.num_steps) // cfg.snapshot_every:
                    self.store.save_named(f"step_{self.env_steps // cfg.snapshot_every * cfg.snapshot_every // 1_000_000:04d}M",
                                          self.checkpoint_payload())
                if self.iteration % cfg.checkpoint_every == 0 or self.env_steps >= cfg.total_env_steps:
                    self.save()
        finally:
            stop.restore()
            self.stopped = stop.requested
            metrics.close()
            self.save()
            self.tasks.close()
        return summary

    def save(self) -> Path:
        best = getattr(self, "_best_pending", False)
        self._best_pending = False
        return self.store.save(self.checkpoint_payload(), self.ppo.version, metric=self.best_metric if best else None)

    def _print(self, r: dict) -> None:
        lap = f"{r['lap_time_best']:.2f}s" if r["lap_time_best"] == r["lap_time_best"] else "  -  "
        left = (self.cfg.total_env_steps - r["env_steps"]) / max(r["env_steps_per_s"], 1e-9)  # at the current rate
        print(
            f"it {r['iteration']:>5} | {r['env_steps'] / 1e6:7.2f}M steps | {r['env_steps_per_s']:>7,.0f}/s | "
            f"ETA {eta(left)} | "
            f"ret {r['ep_return']:7.2f} | gates {r['ep_gates']:5.1f} | laps {r['ep_laps']:4.2f} | "
            f"succ {r['success_rate']:4.2f} | crash {r['crash_rate']:4.2f} | lap {lap} | std {r['action_std']:.3f} | "
            f"lr {r['lr']:.1e} | tasks {r['tasks_alive']} switches {r['switches']} "
            f"p {r['p_switch_min'] or 0:.2f}..{r['p_switch_mean'] or 0:.2f}..{r['p_switch_max'] or 0:.2f}",
            flush=True,
        )
