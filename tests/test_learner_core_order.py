"""The learner's order of operations per step without Zenoh (LearnerCore.step in
agileflight/cluster/learner.py): with max_policy_lag > 0 it says what the update takes
before updating, publishes the new weights after it, checkpoints after publishing, and once
training is over writes a final checkpoint and publishes the weights marked done."""
from __future__ import annotations

import pytest
import torch

from agileflight.cluster import wire
from agileflight.cluster.learner import LearnerCore
from agileflight.rl.ppo import Rollout
from agileflight.cluster.run_config import load_cluster_run_config

from procs import CLUSTER_CONFIG

T, N = 20, 4  # cluster_tiny.yaml's rollout_steps; slots of one rollout


def config(*overrides):
    return load_cluster_run_config(CLUSTER_CONFIG, list(overrides))


def rollout_msg(worker: str, seq: int, version: int, learner_life: str) -> wire.RolloutMessage:
    z = torch.zeros(T, N, dtype=torch.bool)
    r = Rollout(torch.randn(T, N, 40), torch.randn(T, N, 4), -torch.rand(T, N), torch.randn(T, N), z, z.clone(),
                torch.randn(N, 40), torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                torch.zeros(0, 40), version)
    ep = wire.episodes_to_arrays([1.0], [2], [0], [False], [False], [])
    data = wire.encode_rollout(r, worker, seq, learner_life, list(range(N)), [0] * N, ep)
    return wire.decode_rollout(data, wire.Limits(steps=T))


class Recorder:
    """The service's two ways out, writing down what the core did when it called them."""

    def __init__(self, core: LearnerCore) -> None:
        self.core = core
        self.events: list[tuple] = []

    def announce_taken(self, version: int, seqs: dict[str, int]) -> None:
        self.events.append(("taken", version, dict(seqs), self.core.version, self.core.iteration))

    def publish_weights(self) -> None:
        core = self.core
        self.events.append(("weights", core.version, core.finished, core.store.latest_version(), core.iteration))

    def step(self):
        return self.core.step(self.announce_taken, self.publish_weights)


def test_nothing_happens_until_the_batch_is_complete(tmp_path):
    core = LearnerCore(config("cluster.max_policy_lag=1", f"cluster.batch_steps={2 * T * N}"), tmp_path)
    core.set_live({"a", "b"})
    core.producers = {"a", "b"}
    out = Recorder(core)
    result = out.step()  # empty batch
    assert result.record is None and result.checkpoint is None and not result.finished_now
    core.offer(rollout_msg("a", 0, 0, core.learner_life))
    assert out.step().record is None  # half the batch's steps, and b has not delivered
    assert out.events == [] and core.version == 0
    core.offer(rollout_msg("b", 0, 0, core.learner_life))
    assert out.step().record["version"] == 1 and [e[0] for e in out.events] == ["taken", "weights"]


def test_asynchronous_step_announces_updates_publishes_then_checkpoints(tmp_path):
    # checkpoint_every 2 (cluster_tiny.yaml): the second update checkpoints
    core = LearnerCore(config("cluster.max_policy_lag=1", f"cluster.batch_steps={T * N}"), tmp_path)
    core.set_live({"a", "b"})
    out = Recorder(core)
    core.offer(rollout_msg("a", 0, 0, core.learner_life))
    first = out.step()
    # taken/1 before the update (version 0 still, announcing version 1), weights after it
    assert out.events == [("taken", 1, {"a": 0}, 0, 0), ("weights", 1, False, None, 1)]
    assert first.record["version"] == 1 and first.checkpoint is None and core.store.latest_version() is None
    core.offer(rollout_msg("b", 0, 0, core.learner_life))  # one version old: fine with lag 1
    second = out.step()
    assert out.events[2:] == [("taken", 2, {"a": 0, "b": 0}, 1, 1), ("weights", 2, False, None, 2)]
    # the checkpoint comes after the weights were published (no checkpoint of version 2 then)
    assert second.checkpoint is not None and core.store.latest_version() == 2
    assert core.time["publish"] > 0.0


def test_synchronous_step_announces_nothing(tmp_path):
    core = LearnerCore(config("cluster.max_policy_lag=0"), tmp_path)
    core.set_live({"a"})
    out = Recorder(core)
    core.offer(rollout_msg("a", 0, 0, core.learner_life))
    result = out.step()
    assert [e[0] for e in out.events] == ["weights"] and result.record["version"] == 1


def test_the_end_of_training_checkpoints_and_publishes_done_weights_once(tmp_path):
    core = LearnerCore(config("cluster.max_policy_lag=0", f"total_env_steps={T * N}"), tmp_path)
    core.set_live({"a"})
    out = Recorder(core)
    core.offer(rollout_msg("a", 0, 0, core.learner_life))
    result = out.step()
    assert result.finished_now and core.finished and result.checkpoint is not None
    # the update's weights, then (after the final checkpoint) the same version marked done
    assert [(e[0], e[1], e[2]) for e in out.events] == [("weights", 1, True), ("weights", 1, True)]
    assert out.events[1][3] == 1  # the final checkpoint was written before the done weights went out
    assert core.offer(rollout_msg("a", 1, 1, core.learner_life)) == "done"
    again = out.step()
    assert not again.finished_now and again.record is None and len(out.events) == 2


def test_a_learner_resumed_finished_announces_nothing(tmp_path):
    cfg = config("cluster.max_policy_lag=0", f"total_env_steps={T * N}")
    core = LearnerCore(cfg, tmp_path)
    core.set_live({"a"})
    core.offer(rollout_msg("a", 0, 0, core.learner_life))
    Recorder(core).step()
    core.metrics.close()
    again = LearnerCore(cfg, tmp_path)
    assert again.finished
    out = Recorder(again)
    assert not out.step().finished_now and out.events == []


@pytest.mark.parametrize("lag", [0, 1])
def test_announced_seqs_are_what_workers_compare_with(tmp_path, lag):
    core = LearnerCore(config(f"cluster.max_policy_lag={lag}", f"cluster.batch_steps={T * N}"), tmp_path)
    core.set_live({"a"})
    out = Recorder(core)
    core.offer(rollout_msg("a", 4, 0, core.learner_life))
    out.step()
    taken = [e for e in out.events if e[0] == "taken"]
    assert taken == ([("taken", 1, {"a": 4}, 0, 0)] if lag else [])
