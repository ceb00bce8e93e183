"""The task set a training config asks for."""
from __future__ import annotations

from pathlib import Path

from agileflight.training.config import DistillConfig, TrainConfig


def make_taskset(cfg: TrainConfig | DistillConfig, log_path: Path | None):
    """The task set for the config: fixed tracks (or EaP's moving gates on them), a sequence
    of tracks, or generated ones with a switching rule. It reads the config's tasks, num_envs,
    rollout_steps and env.max_gates, which a distillation config has as training's does."""
    from agileflight.curriculum.pool import TrackPool
    from agileflight.curriculum.taskset import TaskSet
    from agileflight.tracks.library import resolve_tracks

    t = cfg.tasks
    if t.eap is not None:
        from agileflight.curriculum.eap import EaP

        base = resolve_tracks(t.tracks)
        return EaP(t.eap, [base[i % len(base)] for i in range(cfg.num_envs)], cfg.env.max_gates, log_path=log_path)
    if t.sequence:
        from agileflight.curriculum.sequential import SequentialTasks

        return SequentialTasks.from_names(t.sequence, t.sequence_steps, cfg.num_envs,
                                          cfg.num_envs * cfg.rollout_steps, log_path=log_path)
    if t.tracks:
        return TaskSet.fixed(resolve_tracks(t.tracks), num_slots=cfg.num_envs, log_path=log_path)
    from agileflight.tracks.generate import make_generator, make_mixed_generator, override_items
    from agileflight.tracks.testset import TestSet, build_oof_testset, build_testset

    # neither test set is ever drawn for training
    test = TestSet(build_testset(t.testset_seed) + build_oof_testset(t.testset_seed), t.testset_seed)
    cfg_path = t.generator_config or None
    overrides = override_items(t.generator_overrides)
    gen = (make_mixed_generator(t.mix, cfg_path, exclude=test, overrides=overrides) if t.generator == "mix"
           else make_generator(t.generator, cfg_path, exclude=test, overrides=overrides.get(t.generator)))
    pool = TrackPool(gen, size=t.pool_size, seed_start=t.seed)
    pool.start()
    return TaskSet.from_config(t.switching, cfg.num_envs, pool, log_path=log_path, replay=t.replay)
