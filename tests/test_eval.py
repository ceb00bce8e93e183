"""S_pw and the evaluation harness."""
import json

import pytest

from agileflight.eval.metrics import RunResult, overall, s_pw, track_summary


def test_s_pw_on_a_synthetic_set():
    a = track_summary("a", [RunResult(2, False, 5.0), RunResult(1, False, 4.0), RunResult(0, True, float("inf")),
                            RunResult(3, True, 3.0)])  # crashed after laps: not a success
    b = track_summary("b", [RunResult(0, False, float("inf"))] * 4)  # never lapped
    assert a["success_rate"] == 0.5 and a["crash_rate"] == 0.5
    assert a["fastest_lap_s"] == 4.0 and a["mean_lap_s"] == 4.5
    assert a["score"] == pytest.approx((1 / 5 + 1 / 4) / 2)
    assert b["success_rate"] == 0 and b["score"] == 0 and b["fastest_lap_s"] is None
    c = track_summary("c", [RunResult(0, True, float("inf"), "gate"), RunResult(0, True, float("inf"), "ground"),
                            RunResult(1, True, 4.0, "gate"), RunResult(1, False, 4.0)])
    assert c["crashes"] == {"gate": 2, "ground": 1} and b["crashes"] == {}
    assert s_pw([a, b]) == pytest.approx((0.5 * 0.225 + 0) / 2)
    o = overall([a, b])
    assert o["success_rate"] == pytest.approx(2 / 8) and o["tracks_flown"] == 1


def test_eval_command_writes_the_documented_json(tmp_path):
    from agileflight.cli import main
    from agileflight.config import from_dict
    from agileflight.training.config import TrainConfig
    from agileflight.training.trainer import Trainer

    cfg = from_dict(TrainConfig, {"run": "t", "num_envs": 8, "rollout_steps": 10, "total_env_steps": 80, "threads": 1,
                                  "ppo": {"minibatch": 80, "epochs": 1}, "tasks": {"tracks": ["splits"]}})
    Trainer(cfg, runs_dir=tmp_path, quiet=True).train()
    out = tmp_path / "e.json"
    ckpt = tmp_path / "t" / "checkpoints" / "latest.pt"
    assert main(["eval", "--checkpoint", str(ckpt), "--tracks", "splits", "figure8", "--runs", "3", "--steps", "40",
                 "--seed", "5", "--json", str(out), "--plot", str(tmp_path / "pics")]) == 0
    r = json.loads(out.read_text())
    for k in ("s_pw", "success_rate", "runs", "seed", "tracks"):
        assert k in r
    assert r["runs"] == 3 and r["seed"] == 5 and [t["name"] for t in r["tracks"]] == ["splits", "figure8"]
    for t in r["tracks"]:
        assert set(t) >= {"name", "runs", "success_rate", "crash_rate", "fastest_lap_s", "mean_lap_s", "std_lap_s", "score"}
    assert len(list((tmp_path / "pics").glob("*.png"))) == 2


def test_eval_reports_each_track_set(tmp_path):
    from agileflight.cli import main
    from agileflight.config import from_dict
    from agileflight.training.config import TrainConfig
    from agileflight.training.trainer import Trainer

    cfg = from_dict(TrainConfig, {"run": "t", "num_envs": 8, "rollout_steps": 10, "total_env_steps": 80, "threads": 1,
                                  "ppo": {"minibatch": 80, "epochs": 1}, "tasks": {"tracks": ["splits"]}})
    Trainer(cfg, runs_dir=tmp_path, quiet=True).train()
    out = tmp_path / "e.json"
    ckpt = tmp_path / "t" / "checkpoints" / "latest.pt"
    assert main(["eval", "--checkpoint", str(ckpt), "--tracks", "splits", "configs/testset_oof/cpc.yaml", "oval",
                 "--runs", "2", "--steps", "30", "--json", str(out), "-q"]) == 0
    r = json.loads(out.read_text())
    assert [(s["name"], s["num_tracks"]) for s in r["sets"]] == [("splits", 1), ("configs/testset_oof/cpc.yaml", 1),
                                                                  ("oval", 1)]
    for s, t in zip(r["sets"], r["tracks"]):
        assert s["s_pw"] == t["success_rate"] * t["score"]


def test_recorded_trajectories_keep_each_runs_last_position_after_every_run_has_ended():
    import numpy as np
    import torch

    from agileflight.envs.racing import EnvConfig
    from agileflight.eval.evaluate import Policy, evaluate, make_ppo
    from agileflight.rl.ppo import PPOConfig
    from agileflight.tracks.library import resolve_tracks

    ppo = make_ppo(PPOConfig(), EnvConfig(), init_action=torch.tensor([-1.0, 0, 0, 0]))  # no thrust: all fall
    res = evaluate(Policy(ppo, EnvConfig(), 0, "falls"), resolve_tracks(["splits"]), runs=3, steps=400, record=True)
    traj, crashed = res["_trajectories"], res["_crashed"]
    assert crashed.all()
    last = traj[-1]
    assert np.all(last[:, 2] < 0.5)  # on the ground where they fell, not at the origin
    assert np.all(np.linalg.norm(last[:, :2], axis=1) > 1.0)  # SplitS starts 6.6 m from the origin
    moving = np.linalg.norm(np.diff(traj, axis=0), axis=2).sum(1)
    assert (moving[-100:] == 0).all()  # the window's end: each run stays where it ended
