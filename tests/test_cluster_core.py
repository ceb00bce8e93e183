"""The cluster's library cores without the network: the learner's batching and lag filter,
the task manager's slot ownership, the worker's acting rule (agileflight/cluster/learner.py,
task_manager.py, actor.py)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from agileflight.cluster import wire as M
from agileflight.cluster.actor import ActorCore
from agileflight.cluster.learner import LearnerCore
from agileflight.cluster.task_manager import TaskManagerCore
from agileflight.rl.ppo import Rollout
from agileflight.cluster.run_config import load_cluster_run_config

from procs import CLUSTER_CONFIG as CONFIG

T = 20


def config(*overrides):
    return load_cluster_run_config(CONFIG, list(overrides))


def rollout_msg(worker, version, learner_life, n=4, slots=None):
    z = torch.zeros(T, n, dtype=torch.bool)
    r = Rollout(torch.randn(T, n, 40), torch.randn(T, n, 4), -torch.rand(T, n), torch.randn(T, n), z, z.clone(),
                torch.randn(n, 40), torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                torch.zeros(0, 40), version)
    slots = list(range(n)) if slots is None else slots
    ep = M.episodes_to_arrays([1.0], [2], [0], [False], [False], [])
    return M.decode_rollout(M.encode_rollout(r, worker, 0, learner_life, slots, [0] * n, ep), M.Limits(steps=T))


# ------------------------------------------------------------------------------ learner
def test_learner_sync_batch_waits_for_every_live_producer(tmp_path):
    core = LearnerCore(config("cluster.max_policy_lag=0"), tmp_path)
    core.set_live({"a", "b"})
    assert core.offer(rollout_msg("a", 0, core.learner_life)) == "accepted"
    assert core.ready()  # b has not produced yet: not waited for
    core.update()
    assert core.version == 1 and core.env_steps == 80
    assert core.offer(rollout_msg("b", 0, core.learner_life)) == "stale"  # acted by version 0
    assert core.offer(rollout_msg("a", 1, core.learner_life)) == "accepted"
    assert not core.ready()  # b produces now: the batch waits for it
    assert core.offer(rollout_msg("b", 1, core.learner_life)) == "accepted"
    assert core.ready()
    rec = core.update()
    assert rec["rollouts"] == 2 and rec["batch_steps"] == 160 and rec["lag_max"] == 0
    assert core.lag_hist == {0: 3} and core.dropped["stale"] == 1
    # a worker that leaves is not waited for
    core.offer(rollout_msg("a", 2, core.learner_life))
    assert not core.ready()
    core.worker_left("b")
    assert core.ready()


def test_learner_drops_other_learner_lives_and_rejects_future_versions(tmp_path):
    core = LearnerCore(config(), tmp_path)
    core.set_live({"a"})
    assert core.offer(rollout_msg("a", 0, "previous-learner")) == "other_life"  # the drop kind of another learner life
    with pytest.raises(M.MessageError) as e:
        core.offer(rollout_msg("a", 5, core.learner_life))
    assert e.value.kind == "version"
    assert core.offer(rollout_msg("intruder", 0, core.learner_life)) == "accepted"  # no token: never waited for
    assert "intruder" not in core.producers and not core.batch[0].lag


def test_learner_async_lag_and_batch_steps(tmp_path):
    core = LearnerCore(config("cluster.max_policy_lag=1", "cluster.batch_steps=160"), tmp_path)
    core.set_live({"a", "b"})
    core.offer(rollout_msg("a", 0, core.learner_life))
    core.offer(rollout_msg("b", 0, core.learner_life))
    core.update()
    assert core.offer(rollout_msg("a", 0, core.learner_life)) == "accepted"  # one version old: fine
    assert not core.ready()
    assert core.offer(rollout_msg("a", 1, core.learner_life)) == "accepted"
    assert core.ready()  # 160 steps
    core.update()
    assert core.offer(rollout_msg("b", 0, core.learner_life)) == "stale"  # two versions old
    assert core.lag_hist == {0: 3, 1: 1}


def test_learner_reports_what_an_update_takes(tmp_path):
    core = LearnerCore(config(), tmp_path)
    core.set_live({"a", "b"})
    for worker, seq in (("a", 0), ("b", 0), ("a", 1)):
        msg = rollout_msg(worker, 0, core.learner_life)
        msg.seq = seq
        core.offer(msg)
    stale = rollout_msg("b", 0, "previous-learner")
    stale.seq = 7
    core.offer(stale)  # dropped rollouts count as taken: nothing of b's is waiting
    assert core.taken_seqs() == {"a": 1, "b": 7}
    core.worker_left("b")
    assert core.taken_seqs() == {"a": 1}
    learner_life, version, seqs = M.decode_taken(M.encode_taken(core.learner_life, core.version + 1, core.taken_seqs()))
    assert (learner_life, version, seqs) == (core.learner_life, 1, {"a": 1})


def test_learner_batch_timeout(tmp_path):
    core = LearnerCore(config("cluster.batch_timeout_s=5", "cluster.max_policy_lag=0"), tmp_path)
    core.set_live({"a", "b"})
    core.producers = {"a", "b"}
    core.offer(rollout_msg("a", 0, core.learner_life))
    assert not core.ready()
    assert core.ready(now=core.batch[0].received + 6)


def test_learner_checkpoints_resume_and_evaluate_format(tmp_path):
    core = LearnerCore(config(), tmp_path)
    core.set_live({"a"})
    for v in range(3):
        core.offer(rollout_msg("a", v, core.learner_life))
        core.update()
    core.save()
    ck = torch.load(tmp_path / "checkpoints" / "latest.pt", weights_only=False)
    assert {"ppo", "config", "env_steps", "iteration"} <= set(ck) and ck["config"]["cluster"]["max_policy_lag"] == 0
    again = LearnerCore(config(), tmp_path)
    assert again.resumed_from and again.version == 3 and again.env_steps == 240 and again.learner_life != core.learner_life
    assert again.ppo.norm.count == core.ppo.norm.count
    lines = (tmp_path / "metrics.jsonl").read_text().splitlines()
    assert [json.loads(x)["version"] for x in lines] == [1, 2, 3]


def test_learner_validates_every_k_updates_and_keeps_the_best(tmp_path):
    core = LearnerCore(config("validation.every=2", "validation.tracks=[oval]", "validation.runs=1",
                              "validation.steps=20"), tmp_path, log=lambda line: None)
    core.set_live({"a"})
    for v in range(4):
        core.offer(rollout_msg("a", v, core.learner_life))
        core.step(lambda version, seqs: None, lambda: None)
    val = [json.loads(x) for x in (tmp_path / "metrics.jsonl").read_text().splitlines()]
    val = [r for r in val if "val_score" in r]
    assert [r["iteration"] for r in val] == [2, 4] and all("val_track_oval_success" in r for r in val)
    best = torch.load(tmp_path / "checkpoints" / "best_val.pt", weights_only=False)
    assert best["best_val"] == max(r["val_score"] for r in val) and best["kind"] == "agileflight-cluster"
    assert core.time["validation"] > 0
    again = LearnerCore(config("validation.every=2"), tmp_path, log=lambda line: None)
    assert again.validation.best == core.validation.best  # a restarted learner keeps the best so far


# ------------------------------------------------------------------------------ task manager
def returns(worker, version, push, values):
    return M.decode_returns(M.encode_returns(worker, 0, version, push.slots, push.task_ids, values))


def test_task_manager_join_leave_adopt(tmp_path):
    tm = TaskManagerCore(config(), tmp_path, log=lambda *a: None)
    a = tm.hello("a", 4)
    b = tm.hello("b", 4)
    assert a.slots == [0, 1, 2, 3] and b.slots == [4, 5, 6, 7] and len(a.tracks) == 4
    assert tm.hello("a", 4).slots == a.slots  # asking again: the same slots
    tm.alive("a")
    tm.alive("b")
    tracks_b = [t.name for t in b.tracks]
    assert tm.gone("b") == [4, 5, 6, 7] and tm.unowned() == [4, 5, 6, 7]
    c = tm.hello("c", 6)  # takes b's slots with their tasks, then new ones
    assert c.slots[:4] == [4, 5, 6, 7] and [t.name for t in c.tracks[:4]] == tracks_b and c.task_ids[:4] == b.task_ids
    assert len(c.slots) == 6 and tm.tasks.capacity == 10
    assert tm.returns(returns("b", 0, b, [1.0] * 4)) == []  # from a gone worker: ignored
    assert tm.counts["from_gone"] == 1


def test_task_manager_switches_and_pushes(tmp_path):
    tm = TaskManagerCore(config("tasks.switching.rule=random", "tasks.switching.random.p=1.0", "tasks.switching.min_length=0"), tmp_path,
                         log=lambda *a: None)
    a = tm.hello("a", 4)
    pushes = tm.returns(returns("a", 0, a, [1.0, 2.0, 3.0, 4.0]))
    assert len(pushes) == 1 and not pushes[0].full and pushes[0].slots == a.slots
    assert all(n > o for n, o in zip(pushes[0].task_ids, a.task_ids))
    # the old task ids are stale now
    before = tm.tasks.stale_returns
    assert tm.returns(returns("a", 1, a, [1.0] * 4)) == []
    assert tm.tasks.stale_returns == before + 4
    # a worker the task manager does not know gets a full assignment
    stranger = tm.returns(M.decode_returns(M.encode_returns("z", 0, 0, [40, 41], [0, 0], [1.0, 1.0])))
    assert stranger[0].full and len(stranger[0].slots) == 2 and tm.workers["z"] == stranger[0].slots


def test_task_manager_replays_the_tracks_a_worker_crashed_on(tmp_path):
    tm = TaskManagerCore(config("tasks.switching.rule=random", "tasks.switching.random.p=1.0",
                                "tasks.switching.min_length=0", "tasks.replay.p=1.0"), tmp_path, log=lambda *a: None)
    a = tm.hello("a", 2)
    crashed = a.tracks[0].name
    msg = M.decode_returns(M.encode_returns("a", 0, 0, a.slots, a.task_ids, [1.0, 1.0], crash_rates=[0.01, 0.0]))
    (push,) = tm.returns(msg)
    # slot 0's track (10 crashes per 1000 env-steps) came back; slot 1's (none) did not
    assert push.tracks[0].name == crashed and push.tracks[1].name not in {t.name for t in a.tracks}
    assert tm.tasks.replay.stats()["replayed"] == 1 and tm.status()["replay"]["replayed"] == 1
    # a worker that sends no crash rates still switches, and offers nothing to replay
    (push2,) = tm.returns(returns("a", 0, push, [1.0, 1.0]))
    assert tm.tasks.replay.stats()["offered"] == 2 and len(push2.slots) == 2
    tm.close()


def test_task_manager_state_survives_a_restart(tmp_path):
    cfg = config()
    tm = TaskManagerCore(cfg, tmp_path, log=lambda *a: None)
    a = tm.hello("a", 4)
    for v in range(4):
        tm.returns(returns("a", v, tm._slots_of("a"), [float(v)] * 4))
    tm.save()
    lengths = {s: tm.tasks.rule(s).length for s in a.slots}
    again = TaskManagerCore(cfg, tmp_path, log=lambda *a: None)
    assert again.resumed and again.workers == {"a": a.slots}
    assert {s: again.tasks.rule(s).length for s in a.slots} == lengths
    assert [again.tasks.task_id(s) for s in a.slots] == [tm.tasks.task_id(s) for s in a.slots]
    assert again.reap(now=again.started + 1) == []  # within the grace period
    assert again.reap(now=again.started + cfg.cluster.liveliness_grace_s + 1) == ["a"]
    assert again.unowned() == a.slots
    tm.close()
    again.close()


def test_a_worker_joining_a_restarted_task_manager_takes_the_slots_of_a_silent_one(tmp_path):
    """b dies while the task manager is down and c joins before the grace ran out: c must take
    b's slots, not new ones (b's would then stay owned by nobody for good once reaped), while
    a, heard from since the restart, keeps its own."""
    cfg = config()
    tm = TaskManagerCore(cfg, tmp_path, log=lambda *a: None)
    a, b = tm.hello("a", 4), tm.hello("b", 4)
    tm.save()
    again = TaskManagerCore(cfg, tmp_path, log=lambda *a: None)
    assert again.unconfirmed == {"a", "b"}
    again.returns(returns("a", 0, again._slots_of("a"), [1.0] * 4))  # a is heard from
    c = again.hello("c", 4)
    assert c.slots == b.slots and again.workers["a"] == a.slots and "b" not in again.workers
    assert again.unowned() == [] and len(again.tasks.active_slots) == 8
    d = again.hello("d", 4)  # nobody silent is left: new slots
    assert set(d.slots).isdisjoint(a.slots + b.slots) and len(again.tasks.active_slots) == 12
    tm.close()
    again.close()


@pytest.mark.parametrize("overrides", [
    ("tasks.switching.seed=7",),  # generated tracks: the switching rule's seed
    ("tasks.generator=''", "tasks.tracks=[splits]", "tasks.switching.seed=7"),  # fixed tracks: seed 0
])
def test_cluster_task_set_draws_its_switches_as_make_taskset_does(overrides):
    import dataclasses

    from agileflight.cluster.task_manager import make_cluster_taskset
    from agileflight.training.tasks import make_taskset

    cfg = config(*overrides)
    tasks = make_cluster_taskset(cfg, None)
    base = make_taskset(dataclasses.replace(cfg, num_envs=1), None)
    try:
        assert tasks.capacity == 0 and type(tasks.source) is type(base.source)
        assert tasks.state_dict()["rng"] == base.state_dict()["rng"]
    finally:
        tasks.close()
        base.close()


# ------------------------------------------------------------------------------ worker
def test_actor_core_collects_and_respects_the_lag(tmp_path):
    cfg = config("cluster.max_policy_lag=1")
    src = LearnerCore(cfg, tmp_path)
    actor = ActorCore(cfg, 4, seed=3)
    assert not actor.ready
    w = M.decode_weights(M.encode_weights(src.policy_state(), src.learner_life), actor.actor_shapes())
    actor.load_weights(w.state, w.learner_life)
    tm = TaskManagerCore(cfg, tmp_path / "tm", log=lambda *a: None)
    p = tm.hello("w", 4)
    actor.assign(p.slots, p.task_ids, p.tracks, full=True)
    assert actor.may_collect()
    c = actor.collect()
    assert c.rollout.obs.shape == (T, 4, 40) and c.rollout.version == 0 and c.returns.shape == (4,)
    assert np.allclose(c.returns, c.rollout.rewards.sum(0).numpy())
    assert not actor.may_collect()  # the learner has not taken it yet: wait
    actor.note_taken("previous-learner", 0)
    assert not actor.may_collect()  # another learner life's word does not count
    actor.note_taken(src.learner_life, 0)
    assert actor.may_collect()  # max_policy_lag 1: collect while the learner updates
    assert actor.collect().seq == 1
    actor.note_taken(src.learner_life, 1)
    assert not actor.may_collect()  # at most max_policy_lag + 1 rollouts with one version
    actor.load_weights(w.state, w.learner_life)
    assert actor.may_collect()
    # rollouts_waiting 1: one rollout may wait at the learner while the worker collects the next
    ahead = ActorCore(config("cluster.max_policy_lag=2", "cluster.rollouts_waiting=1"), 4, seed=3)
    ahead.load_weights(w.state, w.learner_life)
    ahead.assign(p.slots, p.task_ids, p.tracks, full=True)
    ahead.collect()
    assert ahead.may_collect()  # its first rollout is not taken yet: collect on
    ahead.collect()
    assert not ahead.may_collect()  # two wait at the learner
    ahead.note_taken(src.learner_life, 0)
    assert ahead.may_collect()
    ahead.collect()
    ahead.note_taken(src.learner_life, 2)
    assert not ahead.may_collect()  # still at most max_policy_lag + 1 rollouts with one version
    sync = ActorCore(config("cluster.max_policy_lag=0"), 4, seed=3)
    sync.load_weights(w.state, w.learner_life)
    sync.assign(p.slots, p.task_ids, p.tracks, full=True)
    sync.collect()
    sync.note_taken(src.learner_life, 0)
    assert not sync.may_collect()  # synchronous: one rollout per version, whatever was taken
    assert not actor.wants(0, src.learner_life) and actor.wants(1, src.learner_life) and actor.wants(0, "new-learner")
    # a partial assignment switches one slot's track
    t = p.tracks[1]
    n = actor.assign([p.slots[0], 999], [50, 51], [t, t], full=False)
    assert n == 1 and actor.task_ids[0] == 50 and actor.env.tracks[0] is t and actor.ignored_slots == 1
    tm.close()


def test_one_learner_update_equals_the_in_process_trainers_on_the_same_batch(tmp_path):
    """A rollout through the wire into LearnerCore.update() gives the same weights, bit for
    bit, as Trainer's PPO.update() on that rollout (same start weights, same RNG state)."""
    from agileflight.training.rollout import EpisodeStats, collect
    from agileflight.training.trainer import Trainer

    cfg = config("ppo.epochs=2", "ppo.minibatch=80", "env.max_steps=15")  # truncations inside the rollout
    trainer = Trainer(cfg, runs_dir=tmp_path / "t", quiet=True)
    core = LearnerCore(cfg, tmp_path / "l")
    core.ppo.load_state_dict(trainer.ppo.state_dict())
    obs = trainer.env.reset()
    rollout, _, _ = collect(trainer.env, trainer.ppo, obs, cfg.rollout_steps, EpisodeStats())
    assert rollout.trunc_obs.shape[0] + int(rollout.terminated.sum()) > 0  # episodes end inside it
    n = cfg.num_envs
    msg = M.decode_rollout(M.encode_rollout(rollout, "w", 0, core.learner_life, list(range(n)), [0] * n),
                           M.Limits(steps=cfg.rollout_steps))
    assert core.offer(msg) == "accepted" and core.ready()

    start = {k: w.clone() for k, w in trainer.ppo.state_dict()["actor"].items()}
    torch.manual_seed(11)
    trainer.ppo.set_progress(rollout.num_steps / cfg.total_env_steps)
    trainer.ppo.update(rollout)
    torch.manual_seed(11)
    core.update()
    a, b = trainer.ppo.state_dict(), core.ppo.state_dict()
    for net in ("actor", "critic"):
        for k, w in a[net].items():
            assert torch.equal(w, b[net][k]), f"{net}.{k}"
    assert torch.equal(a["norm"]["mean"], b["norm"]["mean"]) and a["lr"] == b["lr"]
    assert any(not torch.equal(w, start[k]) for k, w in a["actor"].items())  # the update moved the weights
