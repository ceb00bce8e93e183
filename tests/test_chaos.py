"""`agileflight bench chaos` (services/bench_chaos.py): the cluster under faults and malformed messages.

First, without processes: every malformed message services/chaos_messages.py makes is one
its receiver drops, under the kind it is tallied under, judged by the receivers' own
decoders; none would be accepted; together they cover every kind. Then a one-minute chaos
run for real (a tiny cluster on a free loopback port: workers SIGKILLed and replaced, one
SIGSTOPped and resumed, the learner and the task manager SIGKILLed and restarted, thousands
of malformed messages), whose report must say that every invariant held. The run is a
subprocess in a process group of its own with a hard timeout; teardown stops it (it stops
what it started) and then kills the whole group whatever happens.
"""
from __future__ import annotations

import collections
import json
import os
import signal
import subprocess
import sys

import numpy as np
import pytest

from procs import ROOT, child_env

CHAOS_SECONDS = 60
HARD_TIMEOUT_S = 900  # the whole run, startup and final checks included


# ------------------------------------------------------------------------------ the messages
@pytest.fixture(scope="module")
def ctx():
    from agileflight.cluster import wire
    from agileflight.rl.ppo import PPO, PPOConfig
    from agileflight.tracks.io import track_to_dict
    from agileflight.tracks.library import resolve_tracks
    from services.chaos_messages import Context
    from services.common import Keys

    cfg = PPOConfig()
    cfg.network.actor_hidden = [16]
    cfg.network.critic_hidden = [16]
    ppo = PPO(40, 4, cfg)
    return Context(run="chaos", steps=20, max_bytes=1 << 20, learner_life="life-1", version=5,
                   template={k: tuple(v.shape) for k, v in ppo.actor.state_dict().items()},
                   weights=wire.encode_weights(ppo.policy_state(), "life-1"),
                   track=track_to_dict(resolve_tracks(["splits"])[0]), keys=Keys("chaos"))


def _decode_kind(c, ctx) -> str | None:
    """The kind the receiver's decoder (plus the service's own checks) gives `c`; None: accepted."""
    from agileflight.cluster import wire
    from services.chaos_messages import INTRUDER, OTHER_LIFE

    try:
        if c.target == "learner" and not c.query:
            msg = wire.decode_rollout(c.payload, wire.Limits(max_bytes=ctx.max_bytes, steps=ctx.steps))
            if msg.worker != INTRUDER:
                return "field"
            life = getattr(msg, "learner_life", None) or getattr(msg, "epoch")
            if life != ctx.learner_life:
                return OTHER_LIFE
            return "version" if msg.version > ctx.version else ("stale" if msg.version < ctx.version else None)
        if c.target == "task_manager" and c.query:
            worker, _ = wire.decode_hello(c.payload, wire.Limits(max_bytes=ctx.max_bytes))
            return "field" if worker != INTRUDER else None
        if c.target == "task_manager":
            return "field" if wire.decode_returns(c.payload, wire.Limits(max_bytes=ctx.max_bytes)).worker != INTRUDER \
                else None
        limits = wire.Limits(max_bytes=ctx.max_bytes, steps=ctx.steps, max_gates=ctx.max_gates)
        if c.key == ctx.keys.weights:
            wire.decode_weights(c.payload, ctx.template, limits)
        elif c.key == ctx.keys.taken:
            wire.decode_taken(c.payload, limits)
        else:
            a = wire.decode_assign(c.payload, limits)
            return "owner" if a.worker != c.target.split(":", 1)[1] else None
        return None
    except wire.MessageError as e:
        return e.kind


def test_every_malformed_message_is_dropped_under_its_kind(ctx):
    from agileflight.cluster import wire
    from services.chaos_messages import OTHER_LIFE, QUERY_KINDS, Factory

    f = Factory(seed=3)
    kinds = collections.defaultdict(collections.Counter)
    variants = collections.defaultdict(set)
    for i in range(600):
        size = i % 3 == 0
        for c in (f.rollout(ctx, size), f.returns(ctx, size), f.hello(ctx, size), f.weights(ctx, size), f.taken(ctx),
                  f.assign(ctx, "w0")):
            assert _decode_kind(c, ctx) == c.kind, (c.target, c.variant, c.kind)
            assert c.kind in wire.KINDS
            kinds[c.target.split(":")[0]][c.kind] += 1
            variants[c.target.split(":")[0]].add(c.variant)
        for c in (f.learner_query(ctx), f.tm_query(ctx)):
            assert c.query and c.kind in QUERY_KINDS and c.payload is None
            kinds[c.target + " query"][c.kind] += 1
    content = {"garbage", "schema", "field", "dtype", "shape", "nonfinite", "range", "size"}
    assert set(kinds["learner"]) == content | {"version", "stale", OTHER_LIFE}
    assert set(kinds["task_manager"]) == content
    assert set(kinds["workers"]) == content  # weights and taken: every worker counts them
    assert set(kinds["worker"]) == {"garbage", "schema", "field", "shape", "range", "owner"}  # assignments
    assert set(kinds["learner query"]) == {"key", "parameter"} and set(kinds["task_manager query"]) == {"key"}
    assert {"nonfinite_nan", "nonfinite_inf", "size", "shape_absurd", "version_future", "stale"} <= variants["learner"]


def test_a_crafted_message_that_would_be_accepted_is_never_made(ctx):
    """The guard itself: a rollout at the learner's own life and version is valid, and refused."""
    from services.chaos_messages import INTRUDER, Factory, classify_rollout

    f = Factory(seed=0)
    valid = f._rollout(ctx)  # noqa: SLF001 - the factory's valid base message
    assert classify_rollout(valid, INTRUDER, ctx) is None
    for _ in range(200):
        c = f.rollout(ctx)
        assert classify_rollout(c.payload, INTRUDER, ctx) is not None
    nan = f._rollout(ctx, transform=lambda a: a.obs.__setitem__((0, 0, 0), np.nan))  # noqa: SLF001
    assert classify_rollout(nan, INTRUDER, ctx) == ("invalid", "nonfinite")


# ------------------------------------------------------------------------------ the run
@pytest.mark.slow
def test_chaos_one_minute_every_invariant_holds(tmp_path):
    out = tmp_path / "report.json"
    cmd = [sys.executable, "-m", "agileflight.cli", "bench", "chaos", "--seconds", str(CHAOS_SECONDS), "--workers", "2",
           "--seed", "1", "--out", str(out), "--keep", str(tmp_path / "chaos"), "--timeout", str(HARD_TIMEOUT_S - 60)]
    log = open(tmp_path / "chaos.log", "wb")
    p = subprocess.Popen(cmd, cwd=ROOT, env=child_env(), stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        p.wait(timeout=HARD_TIMEOUT_S)
    finally:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)  # the bench stops what it started
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(p.pid, signal.SIGKILL)  # whatever is left of its group (its services)
        except ProcessLookupError:
            pass
        log.close()
    text = (tmp_path / "chaos.log").read_text(errors="replace")
    assert out.exists(), text[-3000:]
    rep = json.loads(out.read_text())
    broken = {k: v["violations"][:3] for k, v in rep["invariants"].items() if not v["ok"]}
    assert rep["ok"] and not broken and rep["aborted"] is None, (broken, rep["aborted"], text[-3000:])
    assert p.returncode == 0, text[-3000:]
    s = rep["summary"]
    assert s["malformed_sent"] >= 3500 * CHAOS_SECONDS / 60
    assert s["worker_kills"] >= 1 and s["worker_stops"] == 1
    assert s["learner_kills"] == 1 and s["task_manager_kills"] == 1
    assert s["learner_lives"] == 2 and s["version_end"] > s["version_start"]
    assert s["checkpoints_evaluated"] >= 1 and s["checkpoints_loaded"] >= 3
    counted = rep["invariants"]["malformed_counted"]
    assert {"garbage", "schema", "field", "dtype", "shape", "nonfinite", "range", "version", "stale"} <= \
        set(counted["by_kind"]), counted["by_kind"]
    stop = rep["invariants"]["stopped_worker"]["stops"][0]
    assert stop["freed_after_s"] <= 1.0 + 15 and stop["rejoined_after_s"] is not None
    for kill in rep["invariants"]["learner_restart_loss"]["learner_kills"]:
        assert kill["env_steps_lost"] <= kill["bound_env_steps"]
        assert kill["resumed_version"] >= kill["checkpoint_version"]
    assert "chaos HELD" in text
