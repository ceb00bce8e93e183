"""MetricsLog: metrics.jsonl as the trainer writes it, TensorBoard scalars under conventional names."""
import json
import math
import sys

import pytest

from agileflight.metrics_log import MetricsLog, scalar_name

RECORDS = [
    {"iteration": 1, "env_steps": 1000, "time": 1.7e9, "ep_return": -2.5, "ep_gates": 0.5, "success_rate": 0.0,
     "lap_time_best": float("nan"), "policy_loss": 0.1, "value_loss": 2.0, "approx_kl": 0.01, "lr": 3e-4,
     "env_steps_per_s": 5e4, "reward_progress": 0.3, "p_switch_mean": 0.1, "lag_mean": 0.5, "learner_life": "abc",
     "version": 1},
    {"iteration": 2, "env_steps": 2000, "time": 1.7e9 + 10, "ep_return": 1.5, "ep_gates": 2.0, "success_rate": 0.25,
     "lap_time_best": 7.5, "policy_loss": 0.05, "value_loss": 1.0, "approx_kl": 0.02, "lr": 2e-4,
     "env_steps_per_s": 6e4, "reward_progress": 0.6, "p_switch_mean": 0.2, "lag_mean": None, "val_score": 0.12,
     "eval_s_pw": 0.2, "learner_life": "abc", "version": 2},
]


def test_tag_names():
    assert scalar_name("ep_return") == "charts/ep_return"
    assert scalar_name("reward_gate_pass") == "charts/reward_gate_pass"
    assert scalar_name("clip_frac") == "losses/clip_frac"
    assert scalar_name("val_in_s_pw") == "eval/val_in_s_pw" and scalar_name("eval_s_pw") == "eval/eval_s_pw"
    assert scalar_name("env_steps") is None and scalar_name("learner_life") is None


def test_jsonl_is_one_flushed_line_per_record(tmp_path):
    log = MetricsLog(tmp_path, tensorboard=False)
    log.write(RECORDS[0])
    # readable before close: a run in progress can be plotted
    lines = (tmp_path / "metrics.jsonl").read_text().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["env_steps"] == 1000
    log.write(RECORDS[1])
    log.close()
    rows = [json.loads(line) for line in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [1, 2] and math.isnan(rows[0]["lap_time_best"])
    with MetricsLog(tmp_path, tensorboard=False) as again:  # a resumed run appends
        again.write(RECORDS[0])
    assert len((tmp_path / "metrics.jsonl").read_text().splitlines()) == 3
    assert not list(tmp_path.glob("events.out.tfevents.*"))


def test_without_tensorboard_one_line_says_why(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "tensorboard", None)  # as if not installed
    log = MetricsLog(tmp_path, tensorboard=True)
    log.write(RECORDS[0])
    log.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("TensorBoard logging is off: ") and "not installed" in err[0]
    assert not log.tensorboard and (tmp_path / "metrics.jsonl").is_file()


def test_tensorboard_scalars(tmp_path):
    pytest.importorskip("tensorboard", reason="tensorboard is not installed (pip install 'agileflight[tensorboard]')")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    with MetricsLog(tmp_path, tensorboard=True) as log:
        assert log.tensorboard
        for r in RECORDS:
            log.write(r)
    assert list(tmp_path.glob("events.out.tfevents.*"))
    ea = EventAccumulator(str(tmp_path))
    ea.Reload()
    tags = set(ea.Tags()["scalars"])
    for tag in ("charts/ep_return", "charts/ep_gates", "charts/success_rate", "charts/lap_time_best", "charts/lr",
                "charts/env_steps_per_s", "charts/reward_progress", "charts/p_switch_mean", "charts/lag_mean",
                "losses/policy_loss", "losses/value_loss", "losses/approx_kl", "eval/val_score", "eval/eval_s_pw"):
        assert tag in tags, tag
    assert not {"charts/env_steps", "charts/learner_life", "charts/time", "charts/iteration"} & tags
    ret = ea.Scalars("charts/ep_return")
    assert [(e.step, e.value) for e in ret] == [(1000, -2.5), (2000, 1.5)]
    assert [e.step for e in ea.Scalars("charts/lap_time_best")] == [2000]  # NaN left out
    assert [e.step for e in ea.Scalars("charts/lag_mean")] == [1000]  # null left out
    assert ea.Scalars("eval/val_score")[0].value == pytest.approx(0.12)
    assert ret[0].wall_time == pytest.approx(1.7e9)
