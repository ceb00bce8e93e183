"""The start of every run in one process (torch threads and seed, runs/<run>/ and its checkpoints) and what its checkpoints hold."""
from __future__ import annotations

import math
import os
from pathlib import Path

import torch

from agileflight.config import to_dict
from agileflight.rl.checkpoint import CheckpointStore, load_checkpoint


def start_run(cfg, runs_dir: str | Path, resume: bool = False,
              resumable: bool = True) -> tuple[Path, CheckpointStore, dict | None]:
    """(run folder, checkpoint store, the latest checkpoint when resuming).

    `cfg` needs threads, seed, run and keep_checkpoints. A folder that already holds a run
    is an error unless resuming (`resumable`: whether to suggest --resume)."""
    torch.set_num_threads(cfg.threads or os.cpu_count() or 1)
    torch.manual_seed(cfg.seed)
    run_dir = Path(runs_dir) / cfg.run
    run_dir.mkdir(parents=True, exist_ok=True)
    store = CheckpointStore(run_dir / "checkpoints", keep=cfg.keep_checkpoints)
    if resume:
        path = store.path("latest")
        if not path.exists():
            raise FileNotFoundError(f"--resume: no checkpoint in {store.dir}")
        return run_dir, store, load_checkpoint(path)
    if (run_dir / "metrics.jsonl").exists() and store.latest_version() is not None:
        hint = "pass --resume, or choose another run name" if resumable else "choose another run name"
        raise FileExistsError(f"{run_dir} already holds a run: {hint}")
    return run_dir, store, None


def run_checkpoint(kind: str, ppo, cfg, env_steps: int, iteration: int, wall_s: float, **extra) -> dict:
    """A checkpoint of any run (trainer, distiller, cluster learner): what `agileflight eval`,
    `train --init-from` and `export` read (ppo, config), the counters, and the writer's own
    state in `extra` (task set, RNGs, env slots, ...); `kind` names the writer."""
    return {"ppo": ppo.state_dict(), "config": to_dict(cfg), "env_steps": int(env_steps),
            "iteration": int(iteration), "wall_s": float(wall_s), "kind": kind, **extra}


def restore_run(ckpt: dict, tasks, env) -> tuple[int, int, float, float]:
    """Put a resumed run's task set, env slots and torch RNG back as the checkpoint left them;
    returns its (env_steps, iteration, wall_s, best validation score). An older checkpoint
    without env slots restarts every episode (its env RNG is restored instead)."""
    tasks.load_state_dict(ckpt["tasks"])
    tracks = tasks.current_tracks()
    env.set_tracks(list(tracks), list(tracks.values()))
    if "env" in ckpt:
        env.load_state_dict(ckpt["env"])
    else:
        env.gen.set_state(ckpt["env_rng"])
    torch.set_rng_state(ckpt["torch_rng"])
    return (int(ckpt["env_steps"]), int(ckpt["iteration"]), float(ckpt.get("wall_s", 0.0)),
            float(ckpt.get("best_val", -math.inf)))
