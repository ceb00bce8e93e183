"""Validation during a run (training or distillation): every `validation.every` iterations the
policy flies the validation set, the record goes to the metrics, and a new best score is kept
as checkpoints/best_val.pt."""
from __future__ import annotations

import math
import time
from typing import Callable

from agileflight.envs.racing import EnvConfig
from agileflight.metrics_log import MetricsLog
from agileflight.rl.checkpoint import CheckpointStore
from agileflight.rl.ppo import PPO
from agileflight.training.config import ValidationConfig


class ValidationSchedule:
    def __init__(self, cfg: ValidationConfig, store: CheckpointStore, quiet: bool = False,
                 log: Callable[[str], None] | None = None) -> None:
        self.cfg, self.store, self.quiet = cfg, store, quiet
        self.log = log or (lambda line: print(line, flush=True))
        self.best = -math.inf  # the best val_score so far (restored on --resume)
        self.best_iteration: int | None = None  # when it was flown (this process only)
        self.validator = None
        if cfg.every:
            from agileflight.eval.validation import Validator  # builds tracks: only when validating

            if cfg.tracks:
                from agileflight.tracks.library import resolve_tracks

                self.validator = Validator.on_tracks(resolve_tracks(cfg.tracks), cfg.seed, cfg.runs, cfg.steps)
            else:
                self.validator = Validator(cfg.seed, cfg.runs, cfg.steps, scale=cfg.scale)

    def due(self, iteration: int) -> bool:
        return self.validator is not None and iteration % self.cfg.every == 0

    def run(self, ppo: PPO, env_cfg: EnvConfig, iteration: int, env_steps: int, metrics: MetricsLog,
            payload: Callable[[], dict]) -> dict:
        """Fly the validation set now; a new best score writes best_val.pt from `payload()`."""
        t0 = time.perf_counter()
        val = self.validator(ppo, env_cfg, env_steps)
        record = {"iteration": iteration, "env_steps": env_steps, "time": time.time(), **val,
                  "val_seconds": round(time.perf_counter() - t0, 2)}
        metrics.write(record)
        if val["val_score"] > self.best:
            self.best, self.best_iteration = val["val_score"], iteration
            self.store.save_named("best_val", payload())
        if not self.quiet:
            oof = (f", out-of-family {val['val_oof_s_pw']:.4f} (success {val['val_oof_success']:.2f})"
                   if self.validator.out_of_family else "")
            self.log(f"validation at {env_steps / 1e6:.2f}M steps: S_pw in-family {val['val_in_s_pw']:.4f} "
                     f"(success {val['val_in_success']:.2f}){oof}; best {self.best:.4f}")
        return record
