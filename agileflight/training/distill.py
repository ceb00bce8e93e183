"""Teacher-student distillation with DAgger: a state teacher's actions taught to a vision student.

Per iteration: fly the beta mixture of teacher and student on the task set's tracks (every
slot its own), label every visited state with the teacher's deterministic action, add the
samples to the bounded dataset, regress the student's mean action on it; the task set may
then switch slots to new tracks, as in training. Checkpoints have the training format
(`ppo`, `config` with the student's `env` and `ppo`), so `agileflight eval` flies them.
A resumed run continues the student, its optimizer, the task set, every slot's episode and the
RNGs; the aggregated dataset (hundreds of MB of images) is not saved: it refills from the
iterations after the resume.
"""
from __future__ import annotations

import time
from pathlib import Path

import torch
import yaml

from agileflight.config import to_dict
from agileflight.envs.racing import RacingEnv, initial_action
from agileflight.eval.evaluate import load_policy, make_ppo
from agileflight.metrics_log import MetricsLog
from agileflight.training.config import DistillConfig
from agileflight.training.dagger import GateProbe, Replay, fly_mixture, imitation_loss, regress
from agileflight.training.rollout import EpisodeStats
from agileflight.training.rundir import restore_run, run_checkpoint, start_run
from agileflight.training.stop import GracefulStop
from agileflight.training.tasks import make_taskset
from agileflight.training.validate import ValidationSchedule

_VIEW_FIELDS = ("observation_frame", "gate_distance_cap", "gates_observed")  # what the state observation depends on
_LOSS_SAMPLES = 4096  # the newest iteration's samples whose imitation loss is logged (a fixed subset: cheap)


class Distiller:
    def __init__(self, cfg: DistillConfig, runs_dir: str | Path = "runs", quiet: bool = False, resume: bool = False):
        if not cfg.teacher:
            raise FileNotFoundError("distill: no teacher checkpoint (--teacher CKPT or teacher: in the config)")
        self.cfg = cfg
        self.quiet = quiet
        self.dir, self.store, ckpt = start_run(cfg, runs_dir, resume)
        teacher = load_policy(cfg.teacher, cfg.device)
        if teacher.ppo.vision or teacher.ppo.recurrent:
            raise ValueError(f"teacher {cfg.teacher}: must be a feed-forward state policy (network.actor: mlp)")
        self.teacher = teacher.ppo
        # a teacher of another observation (a body-frame one, say) sees the student's env as
        # its own env would show it; the student's normalizer then cannot be the teacher's
        own_view = all(getattr(teacher.env_cfg, f) == getattr(cfg.env, f) for f in _VIEW_FIELDS)
        self.teacher_env = None if own_view else teacher.env_cfg
        (self.dir / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))

        self.tasks = make_taskset(cfg, self.dir / "tasks.jsonl")  # reads num_envs, rollout_steps, env, tasks
        self.env = RacingEnv(cfg.env, self.tasks.initial_tracks(), cfg.device, seed=cfg.seed)
        self.student = make_ppo(cfg.ppo, cfg.env, cfg.device, initial_action(cfg.env))
        # frozen statistics, so that the dataset's inputs keep their meaning across iterations:
        # the teacher's where it sees what the student sees, else those of the first
        # iteration's states (the teacher's own flight at beta_start = 1)
        if self.teacher_env is None:
            self.student.norm.load_state_dict(self.teacher.norm.state_dict())
        self.probe = (GateProbe(self.teacher, cfg.ppo.network.embedding, cfg.dagger.probe_weight, cfg.dagger.lr)
                      if cfg.dagger.probe_weight > 0 or cfg.dagger.pretrain_iterations > 0 else None)
        self.replay = Replay(cfg.dagger.replay_iterations * cfg.num_envs * cfg.rollout_steps)
        self.gen = torch.Generator().manual_seed(cfg.seed + 2)
        self.env_steps = 0
        self.stopped = False  # by SIGTERM, before total_env_steps
        self.iteration = 0
        self.wall_before = 0.0
        self.validation = ValidationSchedule(cfg.validation, self.store, quiet)
        self._env_restored = False
        if ckpt is not None:
            self._restore(ckpt)

    def checkpoint_payload(self) -> dict:
        return run_checkpoint("agileflight-distill", self.student, self.cfg, self.env_steps, self.iteration,
                              self.wall_before + time.time() - self._t0, teacher=self.cfg.teacher,
                              tasks=self.tasks.state_dict(), env=self.env.state_dict(), torch_rng=torch.get_rng_state(),
                              mix_rng=self.gen.get_state(), best_val=self.validation.best,
                              **({"probe": self.probe.state_dict()} if self.probe is not None else {}))

    def _restore(self, ckpt: dict) -> None:
        if ckpt.get("kind") != "agileflight-distill" or "env" not in ckpt:
            raise ValueError(f"--resume: {self.store.path('latest')} is not a resumable distillation checkpoint")
        self.student.load_state_dict(ckpt["ppo"])
        self.env_steps, self.iteration, self.wall_before, self.validation.best = restore_run(ckpt, self.tasks, self.env)
        self.gen.set_state(ckpt["mix_rng"])
        if self.probe is not None and "probe" in ckpt:  # else a probe added on resume starts fresh
            self.probe.load_state_dict(ckpt["probe"])
        self._env_restored = True

    def iterate(self, obs: torch.Tensor, stats: EpisodeStats) -> tuple[torch.Tensor, dict]:
        """One DAgger iteration from observation `obs`; returns the next observation and its record."""
        cfg = self.cfg
        beta = cfg.dagger.beta(self.iteration)
        t0 = time.perf_counter()
        new, obs, rewards, student_share = fly_mixture(self.env, self.student, self.teacher, obs,
                                                       cfg.rollout_steps, beta, self.gen, stats, self.teacher_env)
        if self.iteration == 0 and self.teacher_env is not None:
            self.student.norm.update(new.obs)
        self.replay.add(new)
        self.env_steps += len(new)
        switched = self.tasks.step(self.iteration, rewards.sum(0).numpy())
        if switched:
            self.env.set_tracks(list(switched), list(switched.values()))
            obs = self.env.observation()
        t1 = time.perf_counter()
        pick = torch.randperm(len(new), generator=self.gen)[:_LOSS_SAMPLES]
        held = new.select(pick)
        before = imitation_loss(self.student, held)
        pretraining = cfg.dagger.pretraining(self.iteration)
        lr = cfg.dagger.pretrain_lr if pretraining else cfg.dagger.lr_at(self.env_steps / cfg.total_env_steps)
        # after pretraining, a probe of weight 0 is no part of the loss
        probe = self.probe if pretraining or cfg.dagger.probe_weight > 0 else None
        losses = regress(self.student, self.replay, cfg.dagger, self.gen, lr, probe, probe_only=pretraining)
        after = imitation_loss(self.student, held)
        self.student.version += 1
        self.iteration += 1
        t2 = time.perf_counter()
        return obs, {"iteration": self.iteration, "env_steps": self.env_steps, "beta": beta,
                     "student_share": student_share, "imitation_loss_before": before,
                     "imitation_loss_after": after, **losses, "lr": lr, "pretraining": pretraining,
                     "dataset": len(self.replay),
                     "collect_s": t1 - t0, "update_s": t2 - t1}

    def train(self) -> dict:
        cfg = self.cfg
        self._t0 = time.time()
        obs = self.env.observation() if self._env_restored else self.env.reset()
        stats = EpisodeStats()
        metrics = MetricsLog(self.dir, tensorboard=False)
        last_log, steps_at_log = time.time(), self.env_steps  # a resumed run counts from its checkpoint
        summary: dict = {}
        stop = GracefulStop.install()  # SIGTERM: finish this iteration, save, return
        try:
            while self.env_steps < cfg.total_env_steps and not stop.requested:
                obs, record = self.iterate(obs, stats)
                now = time.time()
                if now - last_log >= cfg.log_every_s or self.env_steps >= cfg.total_env_steps:
                    record.update(time=now, wall_s=round(now - self._t0, 1),
                                  env_steps_per_s=(self.env_steps - steps_at_log) / (now - last_log),
                                  switches=self.tasks.stats()["switches"], **stats.summary())
                    metrics.write(record)
                    summary = record
                    if not self.quiet:
                        self._print(record)
                    stats.clear()
                    last_log, steps_at_log = now, self.env_steps
                if self.validation.due(self.iteration):
                    self.validation.run(self.student, cfg.env, self.iteration, self.env_steps, metrics,
                                        self.checkpoint_payload)
                if self.iteration % cfg.checkpoint_every == 0:
                    self.save()
        finally:
            stop.restore()
            self.stopped = stop.requested
            metrics.close()
            self.save()
            self.tasks.close()
        return summary

    def save(self) -> Path:
        return self.store.save(self.checkpoint_payload(), self.student.version)

    def _print(self, r: dict) -> None:
        print(f"it {r['iteration']:>4} | {r['env_steps'] / 1e6:6.2f}M steps | {r['env_steps_per_s']:>6,.0f}/s | "
              f"beta {r['beta']:.2f} | " + ("pretraining | " if r.get("pretraining") else "")
              + f"imitation {r['imitation_loss_before']:.4f} -> {r['imitation_loss_after']:.4f} | "
              + (f"probe {r['probe_loss']:.3f} | " if "probe_loss" in r else "")
              + f"gates {r['ep_gates']:5.1f} | succ {r['success_rate']:4.2f} | crash {r['crash_rate']:4.2f} | "
              f"data {r['dataset']:,}", flush=True)
