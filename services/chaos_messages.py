"""Malformed messages for `agileflight bench chaos`: every kind a receiver must drop and count.

Nothing here opens a session: `Factory` makes (key, payload, kind) triples for the inbound
keys of each service (the learner's rollouts and queries, the task manager's returns,
hellos and queries, the workers' weights, taken and assignments), and `classify_*` say,
with the receivers' own decoders (agileflight.cluster.wire) and the checks the services add
(the worker named in a message must be the one in its key; the learner life; the policy
lag), under which kind a receiver counts a payload, or None when it would be accepted.
Every payload is classified before it is sent: one that would be accepted is never sent, so
the flood cannot poison the run, and each one is tallied under the kind the receiver will
count it under (random bytes, say, are usually `garbage` but may read as a map without a
schema). The kinds are the wire's (`wire.KINDS`); bad queries are counted by the learner and
the task manager under `key` (an unknown key) and `parameter` (a bad `which=`).

The messages are sent by services/chaos_agent.py; the tallies are checked against the
services' counters by services/bench_chaos.py.
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field

import msgpack
import numpy as np

from agileflight.cluster import wire

INTRUDER = "chaos-intruder"  # the name every flooded message claims (it never owns anything)
OTHER = "chaos-other"  # a second name: messages whose worker is not the one in their key
OTHER_LIFE = "other_life"  # the drop kind of a sample acted by another learner life's weights
QUERY_KINDS = ("key", "parameter")  # how the services count bad queries


@dataclass
class Crafted:
    """One malformed message."""

    target: str  # learner | task_manager | workers (every worker: weights, taken) | worker:<id>
    counter: str  # invalid | dropped | query | worker: which of the receiver's counters counts it
    kind: str  # the kind it is counted under
    variant: str  # how it was made
    key: str  # the key it is put on (or queried)
    payload: bytes | None
    query: bool = False  # sent as a query (hello, status, checkpoint, unknown keys), not put
    parameters: str = ""  # a query's parameters (which=...)


@dataclass
class Context:
    """What the factory needs of the run, the limits its receivers apply and their state."""

    run: str
    steps: int  # rollout_steps
    max_bytes: int  # cluster.max_message_mb in bytes
    max_gates: int = 10  # env.max_gates: the workers' limit on a track's gates
    slots: int = 4  # slots in a crafted rollout
    max_policy_lag: int = 0
    learner_life: str | None = None  # the learner's current life (None: the learner is down)
    version: int = 0  # its current version
    template: dict | None = None  # {parameter: shape} of the actor (None: no weights seen yet)
    weights: bytes | None = None  # a real weights message to deform
    track: dict | None = None  # a valid track mapping (assignments)
    keys: object = None  # services.common.Keys-like: rollouts(w), returns(w), ...

    def limits(self, who: str) -> wire.Limits:
        if who == "learner":
            return wire.Limits(max_bytes=self.max_bytes, steps=self.steps)
        if who == "worker":
            return wire.Limits(max_bytes=self.max_bytes, steps=self.steps, max_gates=self.max_gates)
        return wire.Limits(max_bytes=self.max_bytes)


# ------------------------------------------------------------------------------ classify
def classify_rollout(data: bytes, key_worker: str, ctx: Context) -> tuple[str, str] | None:
    """(counter, kind) the learner counts a payload on rollouts/<key_worker> under; None: accepted."""
    try:
        msg = wire.decode_rollout(data, ctx.limits("learner"))
    except wire.MessageError as e:
        return "invalid", e.kind
    if msg.worker != key_worker:
        return "invalid", "field"
    if msg.learner_life != ctx.learner_life:
        return "dropped", OTHER_LIFE
    if msg.version > ctx.version:
        return "invalid", "version"
    if ctx.version - msg.version > ctx.max_policy_lag:
        return "dropped", "stale"
    return None


def classify_returns(data: bytes, key_worker: str, ctx: Context) -> tuple[str, str] | None:
    try:
        msg = wire.decode_returns(data, ctx.limits("task_manager"))
    except wire.MessageError as e:
        return "invalid", e.kind
    return ("invalid", "field") if msg.worker != key_worker else None


def classify_hello(payload: bytes, key_worker: str, ctx: Context) -> tuple[str, str] | None:
    try:
        worker, _ = wire.decode_hello(payload, ctx.limits("task_manager"))
    except wire.MessageError as e:
        return "invalid", e.kind
    return ("invalid", "field") if worker != key_worker else None


def classify_weights(data: bytes, ctx: Context) -> tuple[str, str] | None:
    try:
        wire.decode_weights(data, ctx.template, ctx.limits("worker"))
    except wire.MessageError as e:
        return "worker", e.kind
    return None


def classify_taken(data: bytes, ctx: Context) -> tuple[str, str] | None:
    try:
        wire.decode_taken(data, ctx.limits("worker"))
    except wire.MessageError as e:
        return "worker", e.kind
    return None


def classify_assign(data: bytes, ident: str, ctx: Context) -> tuple[str, str] | None:
    try:
        a = wire.decode_assign(data, ctx.limits("worker"))
    except wire.MessageError as e:
        return "worker", e.kind
    return ("worker", "owner") if a.worker != ident else None


# ------------------------------------------------------------------------------ helpers
def _unpack(data: bytes) -> dict:
    return msgpack.unpackb(data, raw=False)


def _pack(m: dict) -> bytes:
    return msgpack.packb(m, use_bin_type=True)


def _arr(a: np.ndarray) -> dict:
    a = np.ascontiguousarray(a)
    return {"dtype": a.dtype.name, "shape": list(a.shape), "bytes": a.tobytes()}


class _Arrays:
    """A rollout's arrays (what wire.encode_rollout reads)."""

    def __init__(self, T: int, N: int, D: int = 40, A: int = 4, version: int = 0, rng=None) -> None:
        g = rng or np.random.default_rng(0)
        self.obs = g.normal(size=(T, N, D)).astype(np.float32)
        self.actions = g.normal(size=(T, N, A)).astype(np.float32)
        self.logp = g.normal(size=(T, N)).astype(np.float32)
        self.rewards = g.normal(size=(T, N)).astype(np.float32)
        self.terminated = np.zeros((T, N), np.bool_)
        self.truncated = np.zeros((T, N), np.bool_)
        self.last_obs = g.normal(size=(N, D)).astype(np.float32)
        self.trunc_t = np.zeros(0, np.int64)
        self.trunc_n = np.zeros(0, np.int64)
        self.trunc_obs = np.zeros((0, D), np.float32)
        self.version = version


@dataclass
class Factory:
    """Malformed messages, drawn with a seeded generator."""

    seed: int = 0
    rng: random.Random = field(init=False)
    nprng: np.random.Generator = field(init=False)
    seq: int = 0

    def __post_init__(self) -> None:
        self.rng = random.Random(self.seed)
        self.nprng = np.random.default_rng(self.seed)

    # ------------------------------------------------------------------ generic
    def garbage(self, max_len: int = 2048) -> bytes:
        r = self.rng.random()
        if r < 0.1:
            return b""
        if r < 0.2:
            return _pack([1, 2, 3])  # msgpack, but not a map
        if r < 0.3:
            return b"\xc1" + self.rng.randbytes(self.rng.randint(0, 64))  # 0xc1: never valid msgpack
        return self.rng.randbytes(self.rng.randint(1, max_len))

    def _size(self, ctx: Context) -> bytes:
        return b"\x00" * (ctx.max_bytes + 1 + self.rng.randint(0, 4096))

    def _nextseq(self) -> int:
        self.seq += 1
        return self.seq

    # ------------------------------------------------------------------ rollouts (learner)
    def _rollout(self, ctx: Context, worker: str = INTRUDER, version: int | None = None, life: str | None = None,
                 T: int | None = None, D: int = 40, transform=None) -> bytes:
        T = ctx.steps if T is None else T
        a = _Arrays(T, ctx.slots, D, version=ctx.version if version is None else version, rng=self.nprng)
        if transform is not None:
            transform(a)
        return wire.encode_rollout(a, worker, self._nextseq(), ctx.learner_life if life is None else life,
                                   list(range(1000, 1000 + ctx.slots)), [0] * ctx.slots)

    def rollout(self, ctx: Context, allow_size: bool = False) -> Crafted | None:
        """A rollout the learner drops (needs ctx.learner_life: the learner's current life)."""
        if ctx.learner_life is None:
            return None
        variants = ["garbage", "schema_name", "schema_other", "schema_missing", "field_missing", "field_unknown",
                    "field_type", "field_worker_key", "dtype_obs", "dtype_actions", "dtype_unknown", "shape_dim",
                    "shape_steps", "shape_bytes", "shape_absurd", "nonfinite_nan", "nonfinite_inf", "range_big",
                    "range_term_trunc", "range_dup_slots", "version_future", "stale", "other_life"]
        if allow_size:
            variants.append("size")
        v = self.rng.choice(variants)
        data = self._rollout_variant(v, ctx)
        if data is None:  # e.g. stale at version 0
            v, data = "other_life", self._rollout(ctx, life="chaos-old-life")
        kind = classify_rollout(data, INTRUDER, ctx)
        if kind is None:  # would be accepted: never sent
            raise AssertionError(f"crafted rollout {v} would be accepted")
        return Crafted("learner", kind[0], kind[1], v, ctx.keys.rollouts(INTRUDER), data)

    def _rollout_variant(self, v: str, ctx: Context) -> bytes | None:
        life = "chaos-old-life"
        if v == "garbage":
            return self.garbage()
        if v == "size":
            return self._size(ctx)
        if v == "version_future":
            return self._rollout(ctx, version=ctx.version + 10 ** 6)
        if v == "stale":
            old = ctx.version - ctx.max_policy_lag - 1
            return None if old < 0 else self._rollout(ctx, version=old)
        if v == "other_life":
            return self._rollout(ctx, life=life)
        if v == "field_worker_key":  # a worker other than the key's (and another life: never used anyway)
            return self._rollout(ctx, worker=OTHER, life=life)
        if v == "shape_dim":
            return self._rollout(ctx, D=39, life=life)
        if v == "shape_steps":
            return self._rollout(ctx, T=ctx.steps + self.rng.choice([-1, 1]) if ctx.steps > 1 else 2, life=life)
        if v == "nonfinite_nan":
            def nan(a):
                a.obs[self.rng.randrange(a.obs.shape[0]), 0, self.rng.randrange(40)] = np.nan
            return self._rollout(ctx, life=life, transform=nan)
        if v == "nonfinite_inf":
            def inf(a):
                a.rewards[0, 0] = self.rng.choice([np.inf, -np.inf])
            return self._rollout(ctx, life=life, transform=inf)
        if v == "range_big":
            def big(a):
                a.actions[0, 0, 0] = 1e9
            return self._rollout(ctx, life=life, transform=big)
        if v == "range_term_trunc":
            def both(a):
                a.terminated[1, 0] = True
                a.truncated[1, 0] = True
                a.trunc_t = np.array([1], np.int64)
                a.trunc_n = np.array([0], np.int64)
                a.trunc_obs = np.zeros((1, 40), np.float32)
            return self._rollout(ctx, life=life, transform=both)
        m = _unpack(self._rollout(ctx, life=life))
        if v == "schema_name":
            m["schema"] = self.rng.choice(["rollout/2", "rollout", "ROLLOUT/1", "returns/1", ""])
        elif v == "schema_other":
            return wire.encode_hello(INTRUDER, 4)
        elif v == "schema_missing":
            m.pop("schema")
        elif v == "field_missing":
            m.pop(self.rng.choice(sorted(k for k in m if k != "schema")))
        elif v == "field_unknown":
            m["chaos"] = 1
        elif v == "field_type":
            m["seq"] = self.rng.choice(["1", 1.5, None, [1]])
        elif v == "dtype_obs":
            obs = np.frombuffer(m["obs"]["bytes"], np.float32).astype(np.float64)
            m["obs"] = {"dtype": "float64", "shape": m["obs"]["shape"], "bytes": obs.tobytes()}
        elif v == "dtype_actions":
            act = np.frombuffer(m["actions"]["bytes"], np.float32).astype(np.int32)
            m["actions"] = {"dtype": "int32", "shape": m["actions"]["shape"], "bytes": act.tobytes()}
        elif v == "dtype_unknown":
            m["logp"]["dtype"] = self.rng.choice(["complex128", "float16", "object", "<f4"])
        elif v == "shape_bytes":
            m["rewards"]["bytes"] = m["rewards"]["bytes"][:-4]
        elif v == "shape_absurd":
            m["obs"]["shape"] = [2 ** 40, 2 ** 40, 40]
        elif v == "range_dup_slots":
            slots = np.zeros(ctx.slots, np.int64)
            m["slots"] = _arr(slots)
        return _pack(m)

    # ------------------------------------------------------------------ returns (task manager)
    def returns(self, ctx: Context, allow_size: bool = False) -> Crafted:
        variants = ["garbage", "schema_name", "schema_other", "schema_missing", "field_missing", "field_unknown",
                    "field_type", "field_worker_key", "dtype_values", "shape_values", "shape_absurd",
                    "nonfinite_nan", "nonfinite_inf", "range_big", "range_dup_slots", "range_negative_slot"]
        if allow_size:
            variants.append("size")
        v = self.rng.choice(variants)
        data = self._returns_variant(v, ctx)
        kind = classify_returns(data, INTRUDER, ctx)
        if kind is None:
            raise AssertionError(f"crafted returns {v} would be accepted")
        return Crafted("task_manager", kind[0], kind[1], v, ctx.keys.returns(INTRUDER), data)

    def _valid_returns(self, ctx: Context, worker: str = INTRUDER, values=None) -> bytes:
        n = ctx.slots
        return wire.encode_returns(worker, self._nextseq(), ctx.version, list(range(n)), list(range(n)),
                                   np.zeros(n) if values is None else values)

    def _returns_variant(self, v: str, ctx: Context) -> bytes:
        n = ctx.slots
        if v == "garbage":
            return self.garbage()
        if v == "size":
            return self._size(ctx)
        if v == "field_worker_key":
            return self._valid_returns(ctx, worker=OTHER)
        if v == "nonfinite_nan":
            return self._valid_returns(ctx, values=np.full(n, np.nan))
        if v == "nonfinite_inf":
            values = np.zeros(n)
            values[-1] = np.inf
            return self._valid_returns(ctx, values=values)
        if v == "range_big":
            return self._valid_returns(ctx, values=np.full(n, 1e12))
        if v == "schema_other":
            return wire.encode_hello(INTRUDER, 4)
        m = _unpack(self._valid_returns(ctx))
        if v == "schema_name":
            m["schema"] = self.rng.choice(["returns/2", "rollout/1", "weights/1", "x"])
        elif v == "schema_missing":
            m.pop("schema")
        elif v == "field_missing":
            m.pop(self.rng.choice(sorted(k for k in m if k != "schema")))
        elif v == "field_unknown":
            m["chaos"] = [1, 2]
        elif v == "field_type":
            m["version"] = self.rng.choice(["7", -0.5, True])
        elif v == "dtype_values":
            m["values"] = _arr(np.zeros(n, np.float32))
        elif v == "shape_values":
            m["values"] = _arr(np.zeros(n + 3))
        elif v == "shape_absurd":
            m["values"]["shape"] = [2 ** 52]
        elif v == "range_dup_slots":
            m["slots"] = _arr(np.zeros(n, np.int64))
        elif v == "range_negative_slot":
            m["slots"] = _arr(-np.arange(1, n + 1, dtype=np.int64))
        return _pack(m)

    # ------------------------------------------------------------------ hello (task manager, a query)
    def hello(self, ctx: Context, allow_size: bool = False) -> Crafted:
        variants = ["garbage", "empty", "schema_name", "schema_other", "field_missing", "field_unknown",
                    "field_type", "field_name", "field_worker_key", "range_zero", "range_huge"]
        if allow_size:
            variants.append("size")
        v = self.rng.choice(variants)
        m = {"schema": "hello/1", "worker": INTRUDER, "slots": 4}
        if v == "garbage":
            payload = self.garbage()
        elif v == "empty":
            payload = b""
        elif v == "size":
            payload = self._size(ctx)
        elif v == "schema_other":
            payload = self._valid_returns(ctx)
        else:
            if v == "schema_name":
                m["schema"] = self.rng.choice(["hello/2", "bye/1", "hello"])
            elif v == "field_missing":
                m.pop(self.rng.choice(["worker", "slots"]))
            elif v == "field_unknown":
                m["bye"] = True
            elif v == "field_type":
                m["slots"] = self.rng.choice(["4", 4.0, None])
            elif v == "field_name":
                m["worker"] = self.rng.choice(["bad name!", "", "-x", "a/b", "x" * 200])
            elif v == "field_worker_key":
                m["worker"] = OTHER
            elif v == "range_zero":
                m["slots"] = self.rng.choice([0, -4])
            elif v == "range_huge":
                m["slots"] = 2 ** 40
            payload = _pack(m)
        kind = classify_hello(payload, INTRUDER, ctx)
        if kind is None:
            raise AssertionError(f"crafted hello {v} would be accepted")
        return Crafted("task_manager", kind[0], kind[1], v, ctx.keys.tasks_assign(INTRUDER), payload, query=True)

    # ------------------------------------------------------------------ queries
    def learner_query(self, ctx: Context) -> Crafted:
        token = f"chaos{self.rng.randrange(10 ** 9)}"
        if self.rng.random() < 0.5:
            return Crafted("learner", "query", "key", "unknown_key", f"{ctx.keys.root}/learner/{token}", None,
                           query=True)
        return Crafted("learner", "query", "parameter", "bad_which", ctx.keys.learner_checkpoint, None, query=True,
                       parameters=f"which={token}")

    def tm_query(self, ctx: Context) -> Crafted:
        token = f"chaos{self.rng.randrange(10 ** 9)}"
        return Crafted("task_manager", "query", "key", "unknown_key", f"{ctx.keys.root}/tasks/{token}", None,
                       query=True)

    # ------------------------------------------------------------------ workers
    def weights(self, ctx: Context, allow_size: bool = False) -> Crafted | None:
        """A weights message every worker drops (needs a real one to deform: ctx.weights)."""
        if ctx.weights is None or ctx.template is None:
            return None
        variants = ["garbage", "schema_name", "schema_other", "field_missing", "field_unknown", "field_params",
                    "dtype_param", "shape_param", "nonfinite_nan", "nonfinite_inf", "range_big", "range_var"]
        if allow_size:
            variants.append("size")
        v = self.rng.choice(variants)
        if v == "garbage":
            data = self.garbage()
        elif v == "size":
            data = self._size(ctx)
        elif v == "schema_other":
            data = wire.encode_hello(INTRUDER, 4)
        else:
            m = _unpack(ctx.weights)
            names = sorted(m["actor"])
            name = self.rng.choice(names)
            p = m["actor"][name]
            values = np.frombuffer(p["bytes"], np.float32).copy()
            if v == "schema_name":
                m["schema"] = self.rng.choice(["weights/2", "weights", "rollout/1"])
            elif v == "field_missing":
                m.pop(self.rng.choice(sorted(k for k in m if k != "schema")))
            elif v == "field_unknown":
                m["chaos"] = "x"
            elif v == "field_params":
                m["actor"]["chaos.weight"] = _arr(np.zeros(3, np.float32))
            elif v == "dtype_param":
                m["actor"][name] = {"dtype": "float64", "shape": p["shape"],
                                    "bytes": values.astype(np.float64).tobytes()}
            elif v == "shape_param":
                m["actor"][name] = {"dtype": "float32", "shape": [int(values.size) + 1],
                                    "bytes": np.zeros(values.size + 1, np.float32).tobytes()}
            elif v in ("nonfinite_nan", "nonfinite_inf", "range_big"):
                values[self.rng.randrange(values.size)] = {"nonfinite_nan": np.nan, "nonfinite_inf": np.inf,
                                                            "range_big": 1e9}[v]
                m["actor"][name] = {"dtype": "float32", "shape": p["shape"], "bytes": values.tobytes()}
            elif v == "range_var":
                var = np.frombuffer(m["norm"]["var"]["bytes"], np.float64).copy()
                var[0] = -1.0
                m["norm"]["var"] = _arr(var)
            data = _pack(m)
        kind = classify_weights(data, ctx)
        if kind is None:
            raise AssertionError(f"crafted weights {v} would be accepted")
        return Crafted("workers", kind[0], kind[1], v, ctx.keys.weights, data)

    def taken(self, ctx: Context) -> Crafted:
        v = self.rng.choice(["garbage", "schema_name", "field_missing", "field_unknown", "field_name", "field_type",
                             "range_negative"])
        m = {"schema": "taken/1", "learner_life": "chaos-old-life", "version": 1, "taken": {INTRUDER: 1}}
        if v == "garbage":
            data = self.garbage()
        else:
            if v == "schema_name":
                m["schema"] = "taken/2"
            elif v == "field_missing":
                m.pop(self.rng.choice(["version", "taken", "learner_life"]))
            elif v == "field_unknown":
                m["chaos"] = 0
            elif v == "field_name":
                m["taken"] = {"no such name!": 1}
            elif v == "field_type":
                m["version"] = "one"
            elif v == "range_negative":
                m["taken"] = {INTRUDER: -1}
            data = _pack(m)
        kind = classify_taken(data, ctx)
        if kind is None:
            raise AssertionError(f"crafted taken {v} would be accepted")
        return Crafted("workers", kind[0], kind[1], v, ctx.keys.taken, data)

    def assign(self, ctx: Context, ident: str) -> Crafted:
        v = self.rng.choice(["garbage", "schema_name", "field_missing", "field_track", "shape_tracks",
                             "range_dup_slots", "range_gates", "owner"])
        n = ctx.slots
        track = dict(ctx.track)

        def valid(worker: str, tracks=None) -> dict:
            return {"schema": "assign/1", "worker": worker, "full": False, "slots": _arr(np.arange(n, dtype=np.int64)),
                    "task_ids": _arr(np.zeros(n, np.int64)), "tracks": tracks if tracks is not None else [track] * n}
        if v == "garbage":
            data = self.garbage()
        elif v == "owner":  # a well-formed assignment for another worker, on this one's key
            data = _pack(valid(OTHER))
        else:
            m = valid(ident)
            if v == "schema_name":
                m["schema"] = "assign/2"
            elif v == "field_missing":
                m.pop(self.rng.choice(["full", "slots", "task_ids", "tracks"]))
            elif v == "field_track":
                bad = dict(track)
                bad.pop("gates")
                m["tracks"] = [bad] * n
            elif v == "shape_tracks":
                m["tracks"] = [track] * (n + 1)
            elif v == "range_dup_slots":
                m["slots"] = _arr(np.zeros(n, np.int64))
            elif v == "range_gates":
                gates = [{"position": [3.0 * i, 0.0, 2.0], "yaw_deg": 0.0} for i in range(ctx.max_gates + 1)]
                m["tracks"] = [{**track, "gates": gates, "start": None, "spline": None}] * n
            data = _pack(m)
        kind = classify_assign(data, ident, ctx)
        if kind is None:
            raise AssertionError(f"crafted assignment {v} would be accepted")
        return Crafted(f"worker:{ident}", kind[0], kind[1], v, ctx.keys.assign(ident), data)

