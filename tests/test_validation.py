"""Checkpoint selection on the validation set during training: best_val.pt and val_* metrics."""
from __future__ import annotations

import json

import pytest
import torch

from agileflight.config import from_dict
from agileflight.eval.validation import Validator
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.training.config import TrainConfig
from agileflight.training.trainer import Trainer


def _cfg(**extra) -> TrainConfig:
    return from_dict(TrainConfig, {
        "run": "v", "num_envs": 8, "rollout_steps": 10, "total_env_steps": 8 * 10 * 4, "threads": 1, "log_every_s": 0.0,
        "env": {"max_gates": 12}, "ppo": {"minibatch": 80, "epochs": 1},
        "tasks": {"generator": "mix", "mix": {"spline": 1.0, "elements": 1.0}, "pool_size": 8},
        **extra})


def test_training_validates_every_k_iterations_and_keeps_the_best(tmp_path):
    cfg = _cfg(validation={"every": 2, "runs": 1, "steps": 30}, snapshot_every=160)
    trainer = Trainer(cfg, runs_dir=tmp_path, quiet=True)
    trainer.validation.validator.in_family = trainer.validation.validator.in_family[:2]  # small and quick
    trainer.validation.validator.out_of_family = trainer.validation.validator.out_of_family[:2]
    trainer.train()
    rows = [json.loads(l) for l in (tmp_path / "v" / "metrics.jsonl").read_text().splitlines()]
    val = [r for r in rows if "val_score" in r]
    assert [r["iteration"] for r in val] == [2, 4]
    for r in val:
        assert {"val_in_s_pw", "val_oof_s_pw", "val_in_success", "val_oof_success"} <= set(r)
        assert r["val_score"] == 0.5 * (r["val_in_s_pw"] + r["val_oof_s_pw"])
    ckpts = tmp_path / "v" / "checkpoints"
    best = load_checkpoint(ckpts / "best_val.pt")
    assert best["best_val"] == max(r["val_score"] for r in val)
    assert best["iteration"] == next(r["iteration"] for r in val if r["val_score"] == best["best_val"])
    assert sorted(p.name for p in ckpts.glob("step_*.pt")) == ["step_0000M.pt"]  # 160 and 320 env-steps: floors to 0M


def test_validation_does_not_touch_the_training_random_state():
    cfg = _cfg()
    v = Validator(tracks=([], []))
    from agileflight.tracks.library import load_library_track

    v.in_family, v.out_of_family = [load_library_track("oval")], [load_library_track("splits")]
    v.runs, v.steps = 2, 20
    from agileflight.envs.observation import OBS_DIM
    from agileflight.envs.racing import RacingEnv
    from agileflight.rl.ppo import PPO

    ppo = PPO(OBS_DIM, RacingEnv.act_dim, cfg.ppo)
    torch.manual_seed(3)
    before = torch.get_rng_state()
    out = v(ppo, cfg.env, 0)
    assert torch.equal(before, torch.get_rng_state())
    assert set(out) == {"val_in_s_pw", "val_in_success", "val_oof_s_pw", "val_oof_success", "val_score"}


def test_validation_on_named_tracks_logs_each_track():
    from agileflight.envs.observation import OBS_DIM
    from agileflight.envs.racing import RacingEnv
    from agileflight.rl.ppo import PPO
    from agileflight.tracks.library import load_library_track

    cfg = _cfg()
    v = Validator.on_tracks([load_library_track("oval"), load_library_track("kidney")], runs=2, steps=20)
    out = v(PPO(OBS_DIM, RacingEnv.act_dim, cfg.ppo), cfg.env, 0)
    assert {"val_track_oval_success", "val_track_kidney_success"} <= set(out)
    assert out["val_score"] == out["val_in_s_pw"] and out["val_oof_s_pw"] == 0.0


def test_validation_scale_gives_the_trainer_a_larger_set(tmp_path):
    from agileflight.tracks.testset import VAL_COUNTS, VAL_SPLINE

    trainer = Trainer(_cfg(validation={"every": 2, "runs": 1, "steps": 30, "scale": 2}), runs_dir=tmp_path, quiet=True)
    v = trainer.validation.validator
    assert (len(v.in_family), len(v.out_of_family)) == (2 * VAL_SPLINE, 2 * sum(VAL_COUNTS.values()))
    with pytest.raises(ValueError, match="validation.scale"):
        _cfg(validation={"every": 2, "scale": 0})
