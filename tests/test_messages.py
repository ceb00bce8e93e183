"""The wire format: every message round-trips, and every kind of bad message is rejected
with a reason (agileflight/cluster/wire.py)."""
from __future__ import annotations

import logging
import math

import msgpack
import numpy as np
import pytest
import torch

from agileflight.cluster import wire as M
from agileflight.cluster.config import ClusterConfig
from agileflight.cluster.learner import rollout_of
from agileflight.cluster.run_config import ClusterRunConfig
from agileflight.rl.ppo import PPO, PPOConfig, Rollout
from agileflight.rl.networks import NetworkConfig
from agileflight.tracks.library import load_library_track
from agileflight.training.config import TrainConfig

T, N, D, A = 5, 3, 40, 4


def make_rollout(version: int = 7, seed: int = 0) -> Rollout:
    g = torch.Generator().manual_seed(seed)
    trunc = torch.zeros(T, N, dtype=torch.bool)
    trunc[2, 1] = True
    term = torch.zeros(T, N, dtype=torch.bool)
    term[3, 0] = True
    return Rollout(obs=torch.randn(T, N, D, generator=g), actions=torch.randn(T, N, A, generator=g),
                   logp=torch.randn(T, N, generator=g), rewards=torch.randn(T, N, generator=g),
                   terminated=term, truncated=trunc, last_obs=torch.randn(N, D, generator=g),
                   trunc_t=torch.tensor([2]), trunc_n=torch.tensor([1]), trunc_obs=torch.randn(1, D, generator=g),
                   version=version)


def episodes():
    return M.episodes_to_arrays([1.5, -2.0], [3, 0], [1, 0], [False, True], [True, False], [5.25])


def rollout_bytes(**kw) -> bytes:
    r = kw.pop("rollout", None) or make_rollout()
    args = dict(worker="worker-a", seq=3, learner_life="e1", slots=[4, 5, 6], task_ids=[10, 11, 12],
                episodes=episodes(), timing={"collect_s": 0.5})
    args.update(kw)
    return M.encode_rollout(r, **args)


def mutate(data: bytes, fn) -> bytes:
    """Re-pack a message after fn(map) changed it."""
    m = msgpack.unpackb(data, raw=False)
    fn(m)
    return msgpack.packb(m, use_bin_type=True)


def arr(a) -> dict:
    a = np.ascontiguousarray(a)
    return {"dtype": a.dtype.name, "shape": list(a.shape), "bytes": a.tobytes()}


def rejects(kind: str, data: bytes, decode=M.decode_rollout, **kw) -> str:
    with pytest.raises(M.MessageError) as e:
        decode(data, **kw)
    assert e.value.kind == kind, f"expected {kind}, got {e.value}"
    assert e.value.reason
    return str(e.value)


# ------------------------------------------------------------------------------ round trips
def test_rollout_round_trip():
    r = make_rollout()
    msg = M.decode_rollout(rollout_bytes(rollout=r), M.Limits(steps=T))
    assert (msg.worker, msg.seq, msg.version, msg.learner_life) == ("worker-a", 3, 7, "e1")
    # numpy arrays on the wire; the learner's Rollout of them equals the one sent
    assert isinstance(msg.rollout, M.RolloutArrays) and isinstance(msg.rollout.obs, np.ndarray)
    got = rollout_of(msg.rollout)
    for f in ("obs", "actions", "logp", "rewards", "terminated", "truncated", "last_obs", "trunc_t", "trunc_n", "trunc_obs"):
        a, b = getattr(r, f), getattr(got, f)
        assert a.dtype == b.dtype and torch.equal(a, b), f
    assert got.version == 7 and got.num_steps == T * N
    assert msg.slots.tolist() == [4, 5, 6] and msg.task_ids.tolist() == [10, 11, 12]
    assert msg.episodes["ep_return"].tolist() == [1.5, -2.0] and msg.episodes["lap_times"].tolist() == [5.25]
    assert msg.timing == {"collect_s": 0.5} and msg.size > T * N * D * 4
    # what the learner does with it
    both = Rollout.cat([got, rollout_of(M.decode_rollout(rollout_bytes()).rollout)])
    assert both.num_steps == 2 * T * N and torch.equal(both.obs[:, :N], got.obs)
    before = msg.rollout.obs.copy()
    msg.rollout.obs += 1  # writable: the arrays are the receiver's own, not views of the message bytes
    assert (msg.rollout.obs == before + 1).all()


def test_rollout_optional_fields_round_trip_and_must_fit_the_receiver():
    """An LSTM rollout's hidden_h/hidden_c/starts and a CNN rollout's images travel only when
    set, and only to a receiver whose Limits ask for them (kind "actor" otherwise)."""
    H, img = 6, (8, 10)
    r = make_rollout()
    plain = rollout_bytes(rollout=r)
    r.hidden = (torch.randn(N, H), torch.randn(N, H))
    r.starts = torch.zeros(T, N, dtype=torch.bool)
    r.starts[0] = True
    r.starts[3, 1] = True  # after the truncation at step 2 of slot 1
    r.starts[4, 0] = True  # after the termination at step 3 of slot 0
    r.images = torch.randint(0, 256, (T, N, *img), dtype=torch.uint8)
    data = rollout_bytes(rollout=r)
    assert not {"hidden_h", "hidden_c", "starts", "images"} & set(msgpack.unpackb(plain, raw=False))  # MLP: none
    assert len(data) - len(plain) > T * N * img[0] * img[1]
    both = M.Limits(steps=T, hidden=H, image=img)
    got = rollout_of(M.decode_rollout(data, both).rollout)
    assert torch.equal(got.hidden[0], r.hidden[0]) and torch.equal(got.hidden[1], r.hidden[1])
    assert torch.equal(got.starts, r.starts) and got.images.dtype == torch.uint8 and torch.equal(got.images, r.images)
    joined = Rollout.cat([got, got])
    assert joined.hidden[0].shape == (2 * N, H) and joined.images.shape == (T, 2 * N, *img)
    rejects("actor", data, limits=M.Limits(steps=T))  # an MLP receiver takes neither
    rejects("actor", data, limits=M.Limits(steps=T, image=img))
    rejects("actor", data, limits=M.Limits(steps=T, hidden=H))
    rejects("actor", plain, limits=both)
    rejects("shape", data, limits=M.Limits(steps=T, hidden=H + 1, image=img))
    rejects("shape", data, limits=M.Limits(steps=T, hidden=H, image=(img[1], img[0])))
    late = mutate(data, lambda m: m.update(starts=arr(np.zeros((T, N), np.bool_))))
    assert "start" in rejects("range", late, limits=both)
    rejects("dtype", mutate(data, lambda m: m.update(images=arr(np.zeros((T, N, *img), np.int32)))), limits=both)
    assert "cluster.max_message_mb" in rejects("size", data, limits=M.Limits(max_bytes=len(data) - 1))


def test_weights_round_trip_loads_into_an_actor():
    cfg = PPOConfig(network=NetworkConfig(actor_hidden=[8], critic_hidden=[8]))
    src, dst = PPO(D, A, cfg), PPO(D, A, cfg)
    src.norm.update(torch.randn(50, D) * 3 + 1)
    src.version = 12
    data = M.encode_weights(src.policy_state(), "life-x", done=False)
    template = {k: tuple(v.shape) for k, v in dst.actor.state_dict().items()}
    w = M.decode_weights(data, template)
    assert (w.version, w.learner_life, w.done) == (12, "life-x", False)
    dst.load_policy_state(w.state)
    obs = torch.randn(4, D)
    assert torch.allclose(src.act(obs, deterministic=True)[0], dst.act(obs, deterministic=True)[0])
    assert dst.version == 12 and torch.equal(dst.norm.mean, src.norm.mean)


def test_assign_returns_hello_config_status_checkpoint_round_trip():
    track = load_library_track("splits")
    a = M.decode_assign(M.encode_assign("w1", True, [0, 1], [5, 6], [track, track]))
    assert a.full and a.slots.tolist() == [0, 1] and a.task_ids.tolist() == [5, 6]
    assert np.allclose(a.tracks[0].positions, track.positions) and a.tracks[1].name == track.name
    r = M.decode_returns(M.encode_returns("w1", 2, 9, [0, 1], [5, 6], [1.25, -3.0], {"episodes": 2}, {"dropped": 0}))
    assert r.values.tolist() == [1.25, -3.0] and r.version == 9 and r.episodes == {"episodes": 2.0}
    assert r.crash_rates is None  # optional: a worker may send none
    r = M.decode_returns(M.encode_returns("w1", 2, 9, [0, 1], [5, 6], [1.25, -3.0], crash_rates=[0.01, 0.0]))
    assert r.crash_rates.tolist() == [0.01, 0.0]
    assert M.decode_hello(M.encode_hello("w1", 64)) == ("w1", 64)
    from agileflight.config import to_dict

    sent = ClusterRunConfig(num_envs=16, cluster=ClusterConfig(max_policy_lag=2))
    run, cfg, learner_life = M.decode_config(M.encode_config("r", to_dict(sent), "e"))
    assert run == "r" and learner_life == "e"
    assert isinstance(cfg, ClusterRunConfig) and cfg == sent and cfg.cluster.max_policy_lag == 2
    # a train config without the section is a cluster run with the defaults
    _, cfg, _ = M.decode_config(M.encode_config("r", to_dict(TrainConfig(num_envs=16)), "e"))
    assert cfg.num_envs == 16 and cfg.cluster == ClusterConfig()
    st = M.decode_status(M.encode_status("learner_status/1", {"v": np.int64(3), "x": float("nan"), "l": (1, 2)}),
                         "learner_status/1")
    assert st == {"v": 3, "x": None, "l": [1, 2]}
    assert M.decode_checkpoint(M.encode_checkpoint(4, "best", 0.5, b"abc")) == (4, "best", 0.5, b"abc")
    assert M.decode_error(M.encode_error("nope")) == "nope"


# ------------------------------------------------------------------------------ bad messages
def test_garbage_and_framing_rejected():
    rejects("garbage", b"\x00\xff garbage \x13\x37")
    rejects("garbage", b"")
    rejects("garbage", msgpack.packb([1, 2, 3]))
    rejects("schema", msgpack.packb({"no": "schema"}))
    rejects("schema", M.encode_hello("w", 3))  # a valid message of another schema
    rejects("garbage", rollout_bytes()[:-7])  # truncated


def test_absurd_sizes_rejected():
    data = rollout_bytes()
    rejects("size", data, limits=M.Limits(max_bytes=len(data) - 1))
    # a shape that claims far more than the bytes it brings
    rejects("shape", mutate(data, lambda m: m["obs"].update(shape=[10 ** 9, 10 ** 6, 40])))
    rejects("shape", mutate(data, lambda m: m["obs"].update(shape=[-1, 3, 40])))
    rejects("shape", data, limits=M.Limits(max_slots=N - 1))  # more slots than a receiver takes


def test_wrong_schema_fields_rejected():
    rejects("field", mutate(rollout_bytes(), lambda m: m.pop("logp")))
    rejects("field", mutate(rollout_bytes(), lambda m: m.update(extra=1)))
    rejects("field", mutate(rollout_bytes(), lambda m: m.update(version="7")))
    rejects("field", mutate(rollout_bytes(), lambda m: m.update(obs=[1.0, 2.0])))
    rejects("field", mutate(rollout_bytes(), lambda m: m.update(worker="a/b*")))  # not a key-safe name
    rejects("field", mutate(rollout_bytes(), lambda m: m["episodes"].pop("ep_laps")))
    # the learner life's field is `learner_life`; the name it once had, `epoch`, is an unknown field
    rejects("field", mutate(rollout_bytes(), lambda m: m.update(epoch=m.pop("learner_life"))))


def test_wrong_dtypes_and_shapes_rejected():
    data = rollout_bytes()
    rejects("dtype", mutate(data, lambda m: m.update(obs=arr(np.zeros((T, N, D), np.float64)))))
    rejects("dtype", mutate(data, lambda m: m.update(terminated=arr(np.zeros((T, N), np.uint8)))))
    rejects("dtype", mutate(data, lambda m: m["obs"].update(dtype="object")))
    rejects("shape", mutate(data, lambda m: m.update(actions=arr(np.zeros((T, N, 3), np.float32)))))
    rejects("shape", mutate(data, lambda m: m.update(obs=arr(np.zeros((T, N, 39), np.float32)))))
    rejects("shape", mutate(data, lambda m: m.update(last_obs=arr(np.zeros((N + 1, D), np.float32)))))
    rejects("shape", mutate(data, lambda m: m["rewards"].update(bytes=m["rewards"]["bytes"][:-4])))
    rejects("shape", data, limits=M.Limits(steps=T + 1))  # not the run's rollout length


def test_non_finite_and_absurd_values_rejected():
    def poke(field, value, idx=0):
        def fn(m):
            a = np.frombuffer(m[field]["bytes"], dtype=m[field]["dtype"]).copy()
            a.flat[idx] = value
            m[field]["bytes"] = a.tobytes()
        return mutate(rollout_bytes(), fn)
    rejects("nonfinite", poke("obs", np.nan, 17))
    rejects("nonfinite", poke("rewards", np.inf))
    rejects("nonfinite", poke("logp", -np.inf))
    rejects("nonfinite", poke("trunc_obs", np.nan))
    rejects("range", poke("actions", 1e30))
    rejects("nonfinite", mutate(rollout_bytes(), lambda m: m.update(sent_at=math.nan)))


def test_inconsistent_indices_rejected():
    data = rollout_bytes()
    rejects("range", mutate(data, lambda m: m.update(trunc_t=arr(np.array([T], np.int64)))))
    rejects("range", mutate(data, lambda m: m.update(trunc_n=arr(np.array([-1], np.int64)))))
    rejects("range", mutate(data, lambda m: m.update(slots=arr(np.array([4, 4, 6], np.int64)))))
    both = np.zeros((T, N), bool)
    both[3, 0] = True
    rejects("range", mutate(data, lambda m: m.update(truncated=arr(both))))


def test_versions():
    rejects("range", mutate(rollout_bytes(), lambda m: m.update(version=-1)))
    rejects("range", mutate(rollout_bytes(), lambda m: m.update(version=2 ** 60)))
    assert M.check_version(5, 7) == 2 and M.check_version(7, 7) == 0
    with pytest.raises(M.MessageError) as e:
        M.check_version(8, 7)  # from the future
    assert e.value.kind == "version"


def test_taken_round_trip_and_rejects():
    assert M.decode_taken(M.encode_taken("e", 3, {"w-1": 4, "w-2": 0})) == ("e", 3, {"w-1": 4, "w-2": 0})
    for bad, kind in ((M.pack("taken/1", {"learner_life": "e", "version": 1, "taken": {"w 1": 2}}), "field"),
                      (M.pack("taken/1", {"learner_life": "e", "version": 1, "taken": {"w": -2}}), "range"),
                      (M.pack("taken/1", {"learner_life": "e", "version": 1, "taken": [1]}), "field"),
                      (M.pack("taken/1", {"learner_life": "e", "taken": {}}), "field")):
        with pytest.raises(M.MessageError) as e:
            M.decode_taken(bad)
        assert e.value.kind == kind, bad


def test_bad_weights_assign_returns_hello_rejected():
    cfg = PPOConfig(network=NetworkConfig(actor_hidden=[8], critic_hidden=[8]))
    ppo = PPO(D, A, cfg)
    template = {k: tuple(v.shape) for k, v in ppo.actor.state_dict().items()}
    good = M.encode_weights(ppo.policy_state(), "e")
    other = PPO(D, A, PPOConfig(network=NetworkConfig(actor_hidden=[9], critic_hidden=[8])))
    rejects("shape", M.encode_weights(other.policy_state(), "e"), M.decode_weights, template=template)
    rejects("field", mutate(good, lambda m: m["actor"].pop("log_std")), M.decode_weights, template=template)

    def nan_weight(m):
        k = next(iter(m["actor"]))
        a = np.frombuffer(m["actor"][k]["bytes"], np.float32).copy()
        a[0] = np.nan
        m["actor"][k]["bytes"] = a.tobytes()
    rejects("nonfinite", mutate(good, nan_weight), M.decode_weights, template=template)
    rejects("range", mutate(good, lambda m: m["norm"].update(var=arr(-np.ones(D)))), M.decode_weights)
    rejects("shape", mutate(good, lambda m: m["norm"].update(mean=arr(np.zeros(D + 1)))), M.decode_weights)

    track = load_library_track("splits")
    assign = M.encode_assign("w1", False, [0], [1], [track])

    def nan_gate(m):
        m["tracks"][0]["gates"][0]["position"][0] = float("nan")
    rejects("field", mutate(assign, nan_gate), M.decode_assign)
    rejects("shape", mutate(assign, lambda m: m.update(tracks=[])), M.decode_assign)
    rejects("range", assign, M.decode_assign, limits=M.Limits(max_gates=3))

    ret = M.encode_returns("w1", 0, 0, [0, 1], [0, 1], [1.0, 2.0])
    rejects("nonfinite", mutate(ret, lambda m: m.update(values=arr(np.array([1.0, np.nan])))), M.decode_returns)
    rejects("shape", mutate(ret, lambda m: m.update(task_ids=arr(np.array([0], np.int64)))), M.decode_returns)
    rejects("shape", mutate(ret, lambda m: m.update(crash_rates=arr(np.array([0.0])))), M.decode_returns)
    rejects("range", mutate(ret, lambda m: m.update(crash_rates=arr(np.array([0.0, -0.1])))), M.decode_returns)
    rejects("range", mutate(ret, lambda m: m.update(crash_rates=arr(np.array([0.0, 1.5])))), M.decode_returns)
    rejects("range", M.encode_hello("w1", 0), M.decode_hello)
    rejects("field", M.encode_config("r", {"num_envs": "many"}, "e"), M.decode_config)
    rejects("field", M.encode_config("r", {"no_such_key": 1}, "e"), M.decode_config)
    rejects("field", M.encode_config("r", {"cluster": {"no_such_key": 1}}, "e"), M.decode_config)
    rejects("field", M.encode_config("r", {"cluster": {"lease_ms": 10}}, "e"), M.decode_config)


def test_drop_counter_counts_and_rate_limits(caplog):
    drops = M.DropCounter("rollout", interval=60.0)
    with caplog.at_level(logging.WARNING, logger="agileflight.cluster.wire"):
        for _ in range(5):
            try:
                M.decode_rollout(b"junk")
            except M.MessageError as e:
                drops.drop(e, source="w")
        drops.drop(M.MessageError("stale", "old"))
    assert drops.counts == {"garbage": 5, "stale": 1} and drops.total == 6
    warnings = [r for r in caplog.records if "dropped rollout" in r.getMessage()]
    assert len(warnings) == 2  # one per kind within the interval


def test_episode_arrays_round_trip_into_episode_stats():
    from agileflight.training.rollout import EpisodeStats

    sent = EpisodeStats()
    sent.returns, sent.gates, sent.laps = [1.5, -2.0], [3, 0], [1, 0]
    sent.crashed, sent.success, sent.best = [False, True], [True, False], [5.25]
    got = EpisodeStats()
    got.add_arrays(M.episodes_to_arrays(sent.returns, sent.gates, sent.laps, sent.crashed, sent.success, sent.best))
    got.add_arrays(M.episodes_to_arrays([], [], [], [], [], []))
    assert (got.returns, got.gates, got.laps, got.crashed, got.success, got.best) == \
        (sent.returns, sent.gates, sent.laps, sent.crashed, sent.success, sent.best)
    assert got.summary() == sent.summary()
