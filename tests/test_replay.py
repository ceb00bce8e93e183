"""Failed-track replay: which switched-out tracks are kept, how they come back, and that it is off by default."""
from __future__ import annotations

import json

import numpy as np
import pytest

from agileflight.config import ConfigError, from_dict
from agileflight.curriculum.flatness import NeverSwitch, RandomSwitch
from agileflight.curriculum.pool import FixedTracks
from agileflight.curriculum.replay import FailedTracks, ReplayConfig
from agileflight.curriculum.taskset import TaskSet
from agileflight.training.config import DistillConfig, TrainConfig
from test_taskset import fake_track


def tracks(n):
    return [fake_track(s) for s in range(n)]


def test_offer_keeps_only_crashing_tracks_and_the_worst_when_full():
    buf = FailedTracks(ReplayConfig(p=1.0, size=2, min_crash_rate=2.0, max_replays=2))
    a, b, c, d = tracks(4)
    assert not buf.offer(a, 1.9, 0)  # below min_crash_rate: learned enough
    assert buf.offer(b, 3.0, 0) and buf.offer(c, 5.0, 0)
    assert not buf.offer(d, 2.5, 0)  # full, and no worse than the least bad one kept
    assert buf.offer(d, 4.0, 0)  # evicts b (3.0)
    assert sorted(t.name for t, _, _ in buf.entries) == [c.name, d.name]
    assert not buf.offer(a, 9.0, 2)  # replayed max_replays times: dropped for good
    assert buf.stats() == {"size": 2, "offered": 6, "kept": 3, "replayed": 0, "dropped": 1,
                                "crash_rate_mean": 4.5}


def test_draw_is_weighted_by_crash_rate_and_takes_the_track_out():
    rng = np.random.default_rng(0)
    counts = {"fake-00000": 0, "fake-00001": 0}
    for _ in range(2000):
        buf = FailedTracks(ReplayConfig(p=1.0))
        a, b = tracks(2)
        buf.offer(a, 1000.0 * 0.03, 0)
        buf.offer(b, 1000.0 * 0.01, 1)
        track, replays = buf.draw(rng)
        assert replays == (1 if track is a else 2) and len(buf.entries) == 1
        counts[track.name] += 1
    assert abs(counts["fake-00000"] / 2000 - 0.75) < 0.04  # 3:1, sd 0.01
    empty = FailedTracks(ReplayConfig(p=1.0))
    assert empty.draw(rng) is None


def test_a_crashing_slots_track_comes_back_and_a_clean_one_does_not(tmp_path):
    cfg = ReplayConfig(p=1.0, window=3, min_crash_rate=2.0, max_replays=1)
    ts = TaskSet(2, lambda: RandomSwitch(1.0), FixedTracks(tracks(100)), log_path=tmp_path / "tasks.jsonl",
                 replay=cfg)
    first = ts.initial_tracks()
    # slot 0 crashes 5 times per 1000 steps on its track, slot 1 never
    switched = ts.step(0, np.ones(2), crash_rates=np.array([0.005, 0.0]))
    assert set(switched) == {0, 1}
    # slot 0's failed track came back on the first new task drawn; slot 1 got a new one
    assert switched[0] is first[0] and switched[1].name == "fake-00002"
    lines = [json.loads(l) for l in (tmp_path / "tasks.jsonl").read_text().splitlines()]
    sw = [l for l in lines if l["event"] == "switch"]
    assert sw[0]["crash_rate"] == pytest.approx(5.0) and sw[0]["replays"] == 1
    assert sw[1]["crash_rate"] == 0.0 and sw[1]["replays"] == 0
    # replayed max_replays times: it fails again, yet is not kept
    switched = ts.step(1, np.ones(2), crash_rates=np.array([0.005, 0.0]))
    assert switched[0].name == "fake-00003" and ts.replay.stats()["dropped"] == 1


def test_the_crash_rate_is_the_tracks_last_window_values():
    ts = TaskSet(1, lambda: NeverSwitch(), FixedTracks(tracks(3)), replay=ReplayConfig(p=1.0, window=2))
    ts.initial_tracks()
    for it, rate in enumerate([0.1, 0.002, 0.004]):
        ts.step(it, np.ones(1), crash_rates=np.array([rate]))
    assert list(ts._slots[0].crash_rates) == [0.002, 0.004]


def test_replay_state_round_trips():
    cfg = ReplayConfig(p=0.5, window=4)
    a = TaskSet(4, lambda: RandomSwitch(0.5), FixedTracks(tracks(500)), rng_seed=3, replay=cfg)
    a.initial_tracks()
    rng = np.random.default_rng(1)
    for it in range(20):
        a.step(it, np.ones(4), crash_rates=rng.uniform(0, 0.01, 4))
    assert a.replay.entries
    b = TaskSet(4, lambda: RandomSwitch(0.5), FixedTracks(tracks(500)), rng_seed=99, replay=cfg)
    b.load_state_dict(json.loads(json.dumps(a.state_dict())))
    for it in range(20, 40):
        rates = rng.uniform(0, 0.01, 4)
        sa, sb = a.step(it, np.ones(4), crash_rates=rates), b.step(it, np.ones(4), crash_rates=rates)
        assert {k: v.name for k, v in sa.items()} == {k: v.name for k, v in sb.items()}
    assert a.replay.stats() == b.replay.stats()


def test_off_by_default_the_draws_are_the_papers():
    def run(**kw):
        ts = TaskSet(8, lambda: RandomSwitch(0.3), FixedTracks(tracks(1000)), rng_seed=5, **kw)
        ts.initial_tracks()
        out = []
        for it in range(30):
            out.append(sorted((k, v.name) for k, v in ts.step(it, np.ones(8), crash_rates=np.full(8, 0.01)).items()))
        return out, ts

    plain, ts = run()
    assert plain == run(replay=ReplayConfig(p=0.0))[0]
    assert ts.replay.stats()["offered"] == 0 and "replay" not in ts.stats()
    with pytest.raises(ValueError, match="crash_rates"):
        TaskSet(1, NeverSwitch, FixedTracks(tracks(1)), replay=ReplayConfig(p=0.1)).step(0, np.ones(1))


def test_config_errors_name_the_field():
    with pytest.raises(ConfigError, match="tasks.replay.p"):
        ReplayConfig(p=1.5)
    with pytest.raises(ConfigError, match="tasks.replay.p.*generator"):
        from_dict(TrainConfig, {"tasks": {"tracks": ["splits"], "replay": {"p": 0.2}}})
    with pytest.raises(ConfigError, match="tasks.replay.p.*train"):
        from_dict(DistillConfig, {"tasks": {"generator": "spline", "replay": {"p": 0.2}}})
    cfg = from_dict(TrainConfig, {"tasks": {"generator": "spline", "replay": {"p": 0.2, "size": 64}}})
    assert cfg.tasks.replay == ReplayConfig(p=0.2, size=64)


def test_the_trainer_feeds_crash_rates_and_replays(tmp_path, monkeypatch):
    import agileflight.training.trainer as trainer_module
    from agileflight.training.trainer import Trainer

    cfg = from_dict(TrainConfig, {
        "run": "r", "seed": 0, "num_envs": 4, "rollout_steps": 25, "total_env_steps": 4 * 25 * 3, "threads": 1,
        "log_every_s": 0.0, "checkpoint_every": 3,
        "env": {"max_steps": 200, "sim": {"compile": False}},
        "ppo": {"minibatch": 50, "epochs": 1, "network": {"actor_hidden": [16, 16], "critic_hidden": [16, 16]}},
        "tasks": {"generator": "spline", "pool_size": 4,
                  "switching": {"rule": "random", "min_length": 0, "random": {"p": 1.0}},
                  "replay": {"p": 1.0, "min_crash_rate": 0.0, "max_replays": 5}},
    })
    rollouts, fed = [], []
    collect = trainer_module.collect

    def recording_collect(*a, **kw):
        out = collect(*a, **kw)
        rollouts.append(out[0])
        return out

    monkeypatch.setattr(trainer_module, "collect", recording_collect)
    t = Trainer(cfg, runs_dir=tmp_path, quiet=True)
    step = t.tasks.step
    t.tasks.step = lambda *a, **kw: (fed.append(kw["crash_rates"]), step(*a, **kw))[1]
    try:
        t.train()
    finally:
        t.tasks.close()
    # each slot's crashes per env-step over the rollout, from the rollout's crash flags
    assert len(fed) == 3
    for r, rates in zip(rollouts, fed):
        assert np.array_equal(rates, r.terminated.float().mean(0).numpy())
    lines = [json.loads(l) for l in (tmp_path / "r" / "tasks.jsonl").read_text().splitlines()]
    sw = [l for l in lines if l["event"] == "switch"]
    assert len(sw) == 4 * 3
    # a switch every value: the window holds that rollout's rate alone
    assert [l["crash_rate"] for l in sw] == pytest.approx([1000.0 * float(x) for rates in fed for x in rates])
    # every track was kept (min_crash_rate 0), so every new task after the first switch is a replay
    assert all(l["replays"] >= 1 for l in sw) and t.tasks.replay.stats()["replayed"] == 12


def test_a_rollouts_crash_rates_are_crashes_per_env_step_per_slot():
    import torch

    from agileflight.rl.ppo import Rollout

    T, N = 4, 3
    terminated = torch.zeros(T, N, dtype=torch.bool)
    terminated[0, 0] = terminated[2, 0] = terminated[3, 2] = True
    z = torch.zeros
    r = Rollout(z(T, N, 2), z(T, N, 1), z(T, N), z(T, N), terminated, z(T, N, dtype=torch.bool), z(N, 2),
                z(0, dtype=torch.long), z(0, dtype=torch.long), z(0, 2), version=0)
    rates = r.crash_rates()
    assert rates.dtype == np.float64 and rates.tolist() == [0.5, 0.0, 0.25]
