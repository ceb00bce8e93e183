"""`agileflight experiment run`: one run per seed, the seed in the run name and the config."""
from __future__ import annotations

import yaml

from agileflight.cli import main


def test_experiment_runs_each_seed(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({"run": "tiny", "num_envs": 4, "rollout_steps": 10, "total_env_steps": 40,
                                   "threads": 1, "tensorboard": False, "ppo": {"minibatch": 40, "epochs": 1},
                                   "tasks": {"tracks": ["oval"]}}))
    runs = tmp_path / "runs"
    assert main(["experiment", "run", str(cfg), "--seeds", "0", "3", "--runs-dir", str(runs), "-q"]) == 0
    for seed in (0, 3):
        saved = yaml.safe_load((runs / f"tiny_s{seed}" / "config.yaml").read_text())
        assert saved["seed"] == seed and saved["run"] == f"tiny_s{seed}"
        assert (runs / f"tiny_s{seed}" / "checkpoints" / "latest.pt").exists()
    assert main(["experiment", "run", "no_such_experiment", "--runs-dir", str(runs)]) == 2


def test_experiment_eval_writes_the_picked_and_the_final_checkpoints_results(tmp_path):
    import json

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({"run": "tiny", "num_envs": 4, "rollout_steps": 10, "total_env_steps": 40,
                                   "threads": 1, "tensorboard": False, "ppo": {"minibatch": 40, "epochs": 1},
                                   "tasks": {"tracks": ["oval"]}}))
    runs, out = tmp_path / "runs", tmp_path / "ablations"
    assert main(["experiment", "eval", str(cfg), "--seeds", "1", "--runs-dir", str(runs)]) == 2  # not trained yet: a user error
    assert main(["experiment", "run", str(cfg), "--seeds", "1", "--runs-dir", str(runs), "-q"]) == 0
    assert main(["experiment", "eval", str(cfg), "--seeds", "1", "--runs-dir", str(runs), "--out", str(out),
                 "--tracks", "oval", "splits", "--runs", "2"]) == 0
    for name in ("tiny_s1.json", "tiny_s1_final.json"):  # no validation: both are the final checkpoint
        res = json.loads((out / name).read_text())
        assert res["runs"] == 2 and [s["name"] for s in res["sets"]] == ["oval", "splits"]
        assert res["checkpoint"].endswith("latest.pt")
