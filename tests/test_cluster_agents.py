"""The cluster carries the trainer's non-MLP actors (agileflight/cluster/actor.py, learner.py,
wire.py) without Zenoh: an LSTM actor's memory is carried from one rollout to the next and
travels with it (hidden_h, hidden_c, starts), a CNN actor's rollouts carry its uint8 images;
the learner updates on them, and refuses rollouts that do not fit its actor."""
from __future__ import annotations

import msgpack
import numpy as np
import pytest
import torch

from agileflight.cluster import wire as M
from agileflight.cluster.actor import ActorCore
from agileflight.cluster.learner import LearnerCore
from agileflight.cluster.run_config import load_cluster_run_config
from agileflight.config import ConfigError
from agileflight.tracks.library import load_library_track

from procs import CLUSTER_CONFIG as CONFIG
from test_messages import arr, mutate

SLOTS = 3
LSTM = ("ppo.network.actor=lstm", "ppo.network.lstm_hidden=16", "ppo.bptt=5", "rollout_steps=10",
        "env.max_steps=7")  # episodes end inside every rollout: starts mid-rollout
CNN = ("ppo.network.actor=cnn", "env.observation=vision", "rollout_steps=4")
OPTIONAL = {"hidden_h", "hidden_c", "starts", "images"}


def config(*overrides):
    return load_cluster_run_config(CONFIG, list(overrides))


def setup(cfg, tmp_path, slots: int = SLOTS):
    """A learner and a worker's core acting with its weights (through the wire) on library tracks."""
    learner = LearnerCore(cfg, tmp_path)
    actor = ActorCore(cfg, slots, seed=3)
    w = M.decode_weights(M.encode_weights(learner.policy_state(), learner.learner_life), actor.actor_shapes(),
                         M.run_limits(cfg))
    actor.load_weights(w.state, w.learner_life)
    track = load_library_track("splits")
    actor.assign(list(range(slots)), [0] * slots, [track] * slots, full=True)
    return learner, actor


def encode(collected, actor: ActorCore) -> bytes:
    """As services/worker.py puts it."""
    e = collected.episodes
    ep = M.episodes_to_arrays(e.returns, e.gates, e.laps, e.crashed, e.success, e.best)
    return M.encode_rollout(collected.rollout, "w", collected.seq, actor.learner_life, collected.slots,
                            collected.task_ids, ep, {"collect_s": collected.collect_s})


def refused(data: bytes, limits: M.Limits) -> str:
    with pytest.raises(M.MessageError) as e:
        M.decode_rollout(data, limits)
    return e.value.kind


def update_moves_the_actor(learner: LearnerCore, msg) -> None:
    assert learner.offer(msg) == "accepted" and learner.ready()
    before = {k: v.clone() for k, v in learner.ppo.actor.state_dict().items()}
    learner.update()
    after = learner.ppo.actor.state_dict()
    moved = [k for k in before if not torch.equal(before[k], after[k])]
    assert learner.version == 1 and moved
    return moved


# ------------------------------------------------------------------------------ MLP
def test_mlp_rollouts_carry_no_optional_fields(tmp_path):
    cfg = config()
    learner, actor = setup(cfg, tmp_path)
    c = actor.collect()
    data = encode(c, actor)
    assert not OPTIONAL & set(msgpack.unpackb(data, raw=False)) and actor.memory is None
    msg = M.decode_rollout(data, M.run_limits(cfg))
    assert msg.rollout.hidden is None and msg.rollout.starts is None and msg.rollout.images is None
    assert learner.offer(msg) == "accepted"


def test_lstm_worker_carries_its_memory_and_the_learner_trains_on_it(tmp_path):
    cfg = config(*LSTM)
    learner, actor = setup(cfg, tmp_path)
    assert actor.ppo.recurrent and learner.ppo.recurrent
    T, N, H = cfg.rollout_steps, SLOTS, 16
    c1 = actor.collect()
    r1 = c1.rollout
    assert torch.count_nonzero(r1.hidden[0]) == 0 and bool(r1.starts[0].all())  # fresh slots: zero state, all start
    assert r1.starts.shape == (T, N) and r1.hidden[0].shape == (N, H)
    done = r1.terminated | r1.truncated
    assert bool(done[:-1].any()) and torch.equal(r1.starts[1:], done[:-1])  # episodes restart mid-rollout

    # through the wire: hidden and starts intact
    data = encode(c1, actor)
    msg = M.decode_rollout(data, M.run_limits(cfg))
    a = msg.rollout
    assert a.hidden_h.dtype == np.float32 and a.hidden_c.dtype == np.float32 and a.starts.dtype == np.bool_
    assert np.array_equal(a.hidden_h, r1.hidden[0].numpy()) and np.array_equal(a.hidden_c, r1.hidden[1].numpy())
    assert np.array_equal(a.starts, r1.starts.numpy())

    # the memory at the rollout's end is the actor's state after its steps, and the next rollout starts from it
    with torch.no_grad():
        _, end = actor.ppo.actor.unroll(actor.ppo.norm(r1.obs), r1.hidden, r1.starts)
    carried = (actor.memory[0][0].clone(), actor.memory[0][1].clone())
    assert torch.allclose(carried[0], end[0], atol=1e-6) and torch.allclose(carried[1], end[1], atol=1e-6)
    assert torch.count_nonzero(carried[0]) > 0
    assert torch.equal(actor.memory[1], done[-1])  # the slots whose episode ended start the next one

    # the learner takes it and its update moves the LSTM's weights
    moved = update_moves_the_actor(learner, msg)
    assert any(k.startswith("cell.") for k in moved)

    # new weights do not reset the memory
    w = M.decode_weights(M.encode_weights(learner.policy_state(), learner.learner_life), actor.actor_shapes())
    actor.load_weights(w.state, w.learner_life)
    assert actor.version == 1 and torch.equal(actor.memory[0][0], carried[0])
    c2 = actor.collect()
    assert torch.equal(c2.rollout.hidden[0], carried[0]) and torch.equal(c2.rollout.hidden[1], carried[1])
    assert torch.equal(c2.rollout.starts[0], done[-1])
    assert learner.offer(M.decode_rollout(encode(c2, actor), M.run_limits(cfg))) == "accepted"

    # a slot that gets a new track starts a new episode; the others keep their flags
    flags = actor.memory[1].clone()
    j = int((~flags).nonzero()[0])  # a slot that would go on with its episode
    assert actor.assign([j], [7], [load_library_track("splits")], full=False) == 1
    flags[j] = True
    assert torch.equal(actor.memory[1], flags)
    c3 = actor.collect()
    assert torch.equal(c3.rollout.starts[0], flags)  # the actor's step zeroes slot j's state
    # a full reassignment: every slot starts
    actor.assign([0, 1, 2], [8, 9, 10], [load_library_track("splits")] * 3, full=True)
    assert bool(actor.memory[1].all())


def test_lstm_learner_refuses_rollouts_without_its_state(tmp_path):
    cfg = config(*LSTM)
    learner, actor = setup(cfg, tmp_path)
    data = encode(actor.collect(), actor)
    limits = M.run_limits(cfg)

    def strip(m):
        for k in ("hidden_h", "hidden_c", "starts"):
            del m[k]
    bare = mutate(data, strip)
    assert refused(bare, limits) == "actor"
    assert refused(mutate(data, lambda m: m.pop("starts")), limits) == "actor"
    # wrong sizes and values
    assert refused(mutate(data, lambda m: m.update(hidden_h=arr(np.zeros((SLOTS, 8), np.float32)))), limits) == "shape"
    assert refused(mutate(data, lambda m: m.update(hidden_c=arr(np.zeros((SLOTS, 16), np.float64)))), limits) == "dtype"
    nan = np.zeros((SLOTS, 16), np.float32)
    nan[0, 0] = np.nan
    assert refused(mutate(data, lambda m: m.update(hidden_h=arr(nan))), limits) == "nonfinite"
    no_starts = np.zeros((cfg.rollout_steps, SLOTS), np.bool_)  # the steps after episode ends must be starts
    assert refused(mutate(data, lambda m: m.update(starts=arr(no_starts))), limits) == "range"
    # an MLP learner refuses the LSTM's rollout; an LSTM learner refuses one decoded without the state
    mlp_limits = M.Limits(steps=cfg.rollout_steps)
    assert refused(data, mlp_limits) == "actor"
    msg = M.decode_rollout(bare, mlp_limits)
    with pytest.raises(M.MessageError) as e:
        learner.offer(msg)
    assert e.value.kind == "actor" and "LSTM" in str(e.value)
    assert learner.batch == [] and learner.rollouts_in == 0 and "w" not in learner.per_worker  # never reached it


def test_a_run_that_observes_more_gates_carries_its_observation_size(tmp_path):
    cfg = config("env.gates_observed=3")
    learner, actor = setup(cfg, tmp_path)
    data = encode(actor.collect(), actor)
    msg = M.decode_rollout(data, M.run_limits(cfg))
    assert msg.rollout.obs.shape[-1] == 52
    update_moves_the_actor(learner, msg)
    assert refused(data, M.run_limits(config())) == "shape"  # a learner of the paper's 40 values refuses it


# ------------------------------------------------------------------------------ CNN
def test_cnn_worker_sends_its_images_and_the_learner_trains_on_them(tmp_path):
    cfg = config(*CNN)
    learner, actor = setup(cfg, tmp_path)
    assert actor.ppo.vision and learner.ppo.vision
    T, N, (Hi, Wi) = cfg.rollout_steps, SLOTS, (cfg.env.image.camera.height, cfg.env.image.camera.width)
    c = actor.collect()
    images = c.rollout.images
    assert images.dtype == torch.uint8 and images.shape == (T, N, Hi, Wi) and int(images.gt(0).sum()) > 0
    data = encode(c, actor)
    assert not {"hidden_h", "hidden_c", "starts"} & set(msgpack.unpackb(data, raw=False))
    assert abs(len(data) - actor.rollout_bytes()) < 0.05 * len(data) + 4096  # the size estimate
    msg = M.decode_rollout(data, M.run_limits(cfg))
    assert msg.rollout.images.dtype == np.uint8 and np.array_equal(msg.rollout.images, images.numpy())
    moved = update_moves_the_actor(learner, msg)
    assert any(k.startswith("encoder.") for k in moved)  # the CNN learned from the images


def test_cnn_learner_refuses_rollouts_without_fitting_images(tmp_path):
    cfg = config(*CNN)
    learner, actor = setup(cfg, tmp_path)
    data = encode(actor.collect(), actor)
    limits = M.run_limits(cfg)
    T, N = cfg.rollout_steps, SLOTS
    assert limits.image == (84, 84)
    assert refused(mutate(data, lambda m: m.pop("images")), limits) == "actor"
    def images(shape, dtype=np.uint8) -> bytes:
        return mutate(data, lambda m: m.update(images=arr(np.zeros(shape, dtype))))
    assert refused(images((T, N, 84, 84), np.float32), limits) == "dtype"
    assert refused(images((T, N, 84, 84), np.int32), limits) == "dtype"
    assert refused(images((T, N, 42, 84)), limits) == "shape"
    assert refused(images((T, N, 84 * 84)), limits) == "shape"
    assert refused(images((T + 1, N, 84, 84)), limits) == "shape"
    assert M.decode_rollout(images((T, N, 84, 84)), limits).rollout.images.shape == (T, N, 84, 84)
    assert refused(data, M.Limits(steps=T)) == "actor"  # an MLP learner takes no images
    # a CNN learner refuses a rollout decoded without images (or with the wrong ones)
    msg = M.decode_rollout(mutate(data, lambda m: m.pop("images")), M.Limits(steps=T))
    with pytest.raises(M.MessageError) as e:
        learner.offer(msg)
    assert e.value.kind == "actor" and not learner.batch
    msg.rollout.images = np.zeros((T, N, 84, 84), np.float32)
    with pytest.raises(M.MessageError) as e:
        learner.offer(msg)
    assert e.value.kind == "dtype" and not learner.batch and learner.rollouts_in == 0


def test_a_vision_rollout_larger_than_max_message_mb_is_a_config_error():
    # 128 slots x 100 steps x 84 x 84 bytes: about 88 MiB, over cluster_tiny's 2 MiB
    with pytest.raises(ConfigError, match="cluster.max_message_mb"):
        ActorCore(config(*CNN, "rollout_steps=100"), 128)
    big = ActorCore(config(*CNN, "rollout_steps=100", "cluster.max_message_mb=128"), 128)
    assert 88 * 2**20 < big.rollout_bytes() < 90 * 2**20
