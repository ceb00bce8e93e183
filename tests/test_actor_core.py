"""A worker's decisions without Zenoh (agileflight/cluster/actor.py): which weights it takes
of those that arrived, and whether it collects with the weights it has, waits for newer
ones, or gives up waiting after cluster.weights_timeout_s."""
from __future__ import annotations

import pytest
import torch

from agileflight.cluster import wire
from agileflight.cluster.actor import COLLECT, TIMED_OUT, WAIT, ActorCore
from agileflight.cluster.run_config import load_cluster_run_config
from agileflight.tracks.library import load_library_track

from procs import CLUSTER_CONFIG

TIMEOUT_S = 10.0  # cluster_tiny.yaml's cluster.weights_timeout_s


def config(*overrides):
    return load_cluster_run_config(CLUSTER_CONFIG, list(overrides))


def weights(source: ActorCore, version: int, learner_life: str, done: bool = False) -> wire.WeightsMessage:
    """A weights/1 message of `source`'s actor, as a worker decodes it."""
    state = {**source.ppo.policy_state(), "version": version}
    return wire.decode_weights(wire.encode_weights(state, learner_life, done=done), source.actor_shapes())


def ready_actor(*overrides, slots: int = 2) -> ActorCore:
    """An actor with weights (version 0 of learner life "L1") and a track on each slot."""
    actor = ActorCore(config(*overrides), slots, seed=1)
    assert actor.take_weights([weights(actor, 0, "L1")]).loaded
    track = load_library_track("splits")
    actor.assign(list(range(slots)), [0] * slots, [track] * slots, full=True)
    return actor


# ------------------------------------------------------------------------------ which weights
def test_take_weights_loads_the_newest_and_ignores_older_ones():
    actor = ActorCore(config(), 2, seed=1)
    assert actor.take_weights([]).chosen is None and not actor.has_weights
    choice = actor.take_weights([weights(actor, 3, "L1"), weights(actor, 5, "L1"), weights(actor, 4, "L1")])
    assert choice.loaded and not choice.new_learner and choice.chosen.version == 5
    assert actor.version == 5 and actor.learner_life == "L1" and actor.has_weights
    same = actor.take_weights([weights(actor, 5, "L1")])  # nothing newer: nothing loaded, nothing stale
    assert not same.loaded and not same.stale
    older = actor.take_weights([weights(actor, 2, "L1")])
    assert older.stale and not older.loaded and actor.version == 5


def test_take_weights_follows_a_new_learner_life_even_to_a_lower_version():
    actor = ActorCore(config(), 2, seed=1)
    actor.take_weights([weights(actor, 7, "L1")])
    # a restarted learner resumed from an older checkpoint: its life's weights win
    choice = actor.take_weights([weights(actor, 7, "L1"), weights(actor, 3, "L2")])
    assert choice.loaded and choice.new_learner and actor.version == 3 and actor.learner_life == "L2"
    assert not actor.take_weights([weights(actor, 9, "L1"), weights(actor, 3, "L2")]).loaded  # the last life wins


def test_weights_marked_done_finish_the_run():
    actor = ActorCore(config(), 2, seed=1)
    actor.take_weights([weights(actor, 4, "L1")])
    assert not actor.training_finished
    choice = actor.take_weights([weights(actor, 4, "L1", done=True)])  # the same version, marked done
    assert not choice.loaded and actor.training_finished


# ------------------------------------------------------------------------------ collect or wait
def test_no_weights_or_no_tracks_only_waits():
    actor = ActorCore(config(), 2, seed=1)
    assert actor.wait_decision(0.0) == WAIT
    assert actor.wait_decision(10 * TIMEOUT_S) == WAIT  # never times out into collect() without weights
    actor.take_weights([weights(actor, 0, "L1")])
    assert actor.wait_decision(10 * TIMEOUT_S) == WAIT  # weights but no tracks yet
    with pytest.raises(RuntimeError):
        actor.collect()


def test_synchronous_worker_waits_for_new_weights_then_gives_up_after_the_timeout():
    actor = ready_actor("cluster.max_policy_lag=0")
    assert actor.weights_timeout_s == TIMEOUT_S
    assert actor.wait_decision(0.0) == COLLECT  # fresh weights
    actor.collect()
    actor.note_taken("L1", actor.seq)
    assert actor.wait_decision(0.0) == WAIT  # synchronous: one rollout per version, taken or not
    assert actor.wait_decision(TIMEOUT_S - 0.01) == WAIT
    assert actor.wait_left_s(TIMEOUT_S - 4.0) == pytest.approx(4.0) and actor.wait_left_s(2 * TIMEOUT_S) == 0.0
    assert actor.wait_decision(TIMEOUT_S) == TIMED_OUT
    assert actor.wait_decision(TIMEOUT_S + 100.0) == TIMED_OUT
    version = actor.version
    actor.give_up_waiting()  # act again with the weights it has
    assert actor.wait_decision(0.0) == COLLECT
    collected = actor.collect()
    assert collected.rollout.version == version and collected.seq == 1
    assert actor.wait_decision(0.0) == WAIT  # and waits again for the next version
    actor.take_weights([weights(actor, version + 1, "L1")])
    assert actor.wait_decision(0.0) == COLLECT  # new weights: collect at once


def test_the_timeout_counts_only_while_collecting_is_not_allowed():
    actor = ready_actor("cluster.max_policy_lag=0")
    assert actor.wait_decision(TIMEOUT_S * 5) == COLLECT  # weights not acted with: collect, however long ago
    actor.collect()
    assert actor.wait_decision(TIMEOUT_S * 5) == TIMED_OUT


def test_asynchronous_worker_collects_once_its_rollout_is_taken():
    actor = ready_actor("cluster.max_policy_lag=1")
    actor.collect()
    assert actor.wait_decision(0.0) == WAIT  # the learner has not taken it yet
    actor.note_taken("an-old-learner", 0)
    assert actor.wait_decision(0.0) == WAIT  # another learner life's word does not count
    actor.note_taken("L1", 0)
    assert actor.wait_decision(0.0) == COLLECT  # collect while the learner updates
    actor.collect()
    actor.note_taken("L1", 1)
    assert actor.wait_decision(0.0) == WAIT  # at most max_policy_lag + 1 rollouts with one version
    assert actor.wait_decision(TIMEOUT_S) == TIMED_OUT
    actor.give_up_waiting()
    assert actor.wait_decision(0.0) == COLLECT


def test_a_collected_rollout_is_what_the_wire_carries():
    actor = ready_actor()
    collected = actor.collect()
    T = actor.cfg.rollout_steps
    assert collected.rollout.obs.shape == (T, 2, 40) and collected.returns.shape == (2,)
    assert torch.allclose(collected.rollout.rewards.sum(0).double(), torch.from_numpy(collected.returns))
