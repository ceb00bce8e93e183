"""The wire: every message the services exchange, encoded, decoded and validated here only.

A message is a msgpack map with `schema` ("rollout/1", ...) and its fields; an array travels
as `{dtype, shape, bytes}` (C order, little endian). `decode_*` never trusts its input: it
checks the size before unpacking, then the schema, the exact set of fields, their types,
every array's dtype, shape and byte length, that float values are finite (and not absurdly
large), that indices are in range and that names are sane. Anything wrong raises a
`MessageError` whose `kind` is one of `KINDS` and whose text says what. Receivers drop such a
message and count it in a `DropCounter`, which warns at most once per interval per kind:
no message can crash a service or reach the optimizer.

Actors: a rollout of an LSTM actor also carries the actor's state as the rollout starts
(`hidden_h`, `hidden_c` float32 [N, H]) and the episode starts (`starts` bool [T, N]); one of
a CNN actor the images it acted on (`images` uint8 [T, N, H, W], the run's camera). An MLP
rollout has none of these fields. What the receiver's actor needs is in its `Limits`
(`hidden`, `image`; `run_limits(cfg)`): a rollout whose fields do not fit it is an "actor"
error. Sizes: the images dominate a vision rollout, T x N x H x W bytes: 100 steps of 128
slots at 84 x 84 are 90.3 MB of images, 92.7 MB (88.4 MiB) per message, which
`cluster.max_message_mb` (default 512) must allow; an MLP rollout of the same slots is 2.4 MB,
an LSTM one (H = 128) 2.55 MB.

Versions: a rollout carries the policy version that acted and the learner life whose weights
acted (`learner_life`: the id of one learner process, drawn at its start); `check_version`
rejects a version from the future. How old a sample may be is the learner's decision
(`agileflight.cluster.learner`).

| schema            | from -> to                      | what |
|-------------------|---------------------------------|------|
| rollout/1         | worker -> learner               | one rollout of all the worker's slots |
| returns/1         | worker -> task manager          | per-slot cumulative rollout reward, episode counts |
| weights/1         | learner -> workers              | actor weights, normalizer, version, learner life |
| taken/1           | learner -> workers              | each worker's last rollout the next update uses (or dropped) |
| assign/1          | task manager -> worker          | tracks (and task ids) for some or all of its slots |
| hello/1           | worker -> task manager (query)  | "I am W and have n slots" |
| config/1          | learner -> worker (reply)       | the run's resolved config (ClusterRunConfig) |
| learner_status/1, tm_status/1 | services -> `agileflight status` | plain maps |
| checkpoint/1      | learner -> `agileflight pull`   | a checkpoint file's bytes |
| error/1           | any queryable                   | why a query was not answered |

This module knows no Zenoh: it turns library values into bytes and back. A rollout travels
as numpy arrays (`RolloutArrays`), not as the learner's `Rollout`, which the learner core
makes of them (agileflight/cluster/learner.py).
"""
from __future__ import annotations

import logging
import math
import re
import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import msgpack
import numpy as np

__all__ = [
    "MessageError", "Limits", "run_limits", "DropCounter", "KINDS", "SCHEMAS",
    "pack", "unpack", "check_version", "check_name",
    "RolloutArrays", "RolloutMessage", "ReturnsMessage", "WeightsMessage", "AssignMessage",
    "encode_rollout", "decode_rollout", "encode_returns", "decode_returns",
    "encode_weights", "decode_weights", "encode_taken", "decode_taken", "encode_assign", "decode_assign",
    "encode_hello", "decode_hello", "encode_config", "decode_config",
    "encode_status", "decode_status", "encode_checkpoint", "decode_checkpoint",
    "encode_error", "decode_error",
]

log = logging.getLogger("agileflight.cluster.wire")

# Why a message was dropped (the counters in `agileflight status`).
# "other_life": acted by the weights of another learner life (a previous learner process).
# "actor": a rollout whose optional fields do not fit the receiver's actor (an LSTM learner
# sent one without the recurrent state, a CNN learner one without images, an MLP one with them).
KINDS = ("size", "garbage", "schema", "field", "dtype", "shape", "nonfinite", "range",
         "version", "stale", "other_life", "owner", "actor")

SCHEMAS = ("rollout/1", "returns/1", "weights/1", "taken/1", "assign/1", "hello/1", "config/1",
           "learner_status/1", "tm_status/1", "checkpoint/1", "error/1")

_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,127}$")
_DTYPES = {"float32": np.float32, "float64": np.float64, "int64": np.int64, "int32": np.int32,
           "bool": np.bool_, "uint8": np.uint8}
_MAX_INT = 2 ** 53


class MessageError(ValueError):
    """A message failed validation; `kind` is one of KINDS."""

    def __init__(self, kind: str, reason: str) -> None:
        assert kind in KINDS, kind
        super().__init__(f"{kind}: {reason}")
        self.kind = kind
        self.reason = reason


@dataclass
class Limits:
    """What a receiver accepts. Shapes beyond these are rejected, not truncated."""

    max_bytes: int = 512 * 1024 * 1024  # whole message, checked before unpacking
    obs_dim: int = 40  # the paper's observation (env.gates_observed: 2)
    act_dim: int = 4
    steps: int | None = None  # the run's rollout_steps (None: any)
    max_abs: float = 1e6  # |x| above this in a rollout's floats is absurd
    max_gates: int = 64  # gates of one track
    max_slots: int = 1 << 20
    hidden: int = 0  # the receiver's LSTM state size: its rollouts carry hidden_h/c and starts (0: not recurrent)
    image: tuple[int, int] | None = None  # (H, W) of a CNN actor's images: its rollouts carry them (None: no images)


def run_limits(cfg, max_bytes: int | None = None) -> Limits:
    """What the services of a run (a ClusterRunConfig) accept: its message size, rollout
    length, observation size and gates, and the optional rollout fields its actor needs."""
    from agileflight.envs.observation import obs_dim  # torch: only the processes that run a policy call this

    net = cfg.ppo.network
    cam = cfg.env.image.camera
    return Limits(max_bytes=cfg.cluster.max_message_bytes if max_bytes is None else max_bytes,
                  steps=cfg.rollout_steps, max_gates=cfg.env.max_gates, obs_dim=obs_dim(cfg.env.gates_observed),
                  hidden=net.lstm_hidden if net.actor == "lstm" else 0,
                  image=(cam.height, cam.width) if net.actor == "cnn" else None)


# ------------------------------------------------------------------------------ framing
def pack(schema: str, fields: Mapping[str, Any]) -> bytes:
    if schema not in SCHEMAS:
        raise ValueError(f"unknown schema {schema!r}")
    return msgpack.packb({"schema": schema, **fields}, use_bin_type=True)


def _array(a: np.ndarray) -> dict:
    a = np.ascontiguousarray(a)
    name = a.dtype.name
    if name not in _DTYPES:
        raise ValueError(f"dtype {name} cannot travel")
    if a.dtype.byteorder == ">":
        a = a.astype(a.dtype.newbyteorder("<"))
    return {"dtype": name, "shape": list(a.shape), "bytes": a.tobytes()}


def _np(x) -> np.ndarray:
    """A torch tensor or array-like as a numpy array (no torch import here)."""
    if hasattr(x, "detach"):
        x = x.detach().cpu().numpy()
    return np.asarray(x)


def unpack(data: bytes | bytearray | memoryview, schema: str | tuple[str, ...], limits: Limits | None = None) -> dict:
    """The map of a message of (one of) `schema`, after the size and framing checks."""
    limits = limits or Limits()
    n = len(data)
    if n > limits.max_bytes:
        raise MessageError("size", f"{n} bytes is more than the limit of {limits.max_bytes} (cluster.max_message_mb)")
    if n == 0:
        raise MessageError("garbage", "empty message")
    try:
        m = msgpack.unpackb(bytes(data), raw=False, use_list=True, strict_map_key=True)
    except Exception as e:  # noqa: BLE001 - any decoding failure is garbage
        raise MessageError("garbage", f"not msgpack ({type(e).__name__}: {str(e)[:80]})") from None
    if not isinstance(m, dict):
        raise MessageError("garbage", f"expected a map, got {type(m).__name__}")
    got = m.get("schema")
    wanted = (schema,) if isinstance(schema, str) else tuple(schema)
    if got not in wanted:
        raise MessageError("schema", f"expected {' or '.join(wanted)}, got {str(got)[:40]!r}")
    return m


def _fields(m: dict, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
    keys = set(m) - {"schema"}
    missing = [k for k in required if k not in keys]
    if missing:
        raise MessageError("field", f"{m['schema']}: missing field {missing[0]!r}")
    unknown = sorted(keys - set(required) - set(optional), key=str)
    if unknown:
        raise MessageError("field", f"{m['schema']}: unknown field {str(unknown[0])[:40]!r}")


def _int(m: Mapping, k: str, lo: int = 0, hi: int = _MAX_INT) -> int:
    v = m[k]
    if isinstance(v, bool) or not isinstance(v, int):
        raise MessageError("field", f"{k}: expected an integer, got {type(v).__name__}")
    if not lo <= v <= hi:
        raise MessageError("range", f"{k}: {v} is outside [{lo}, {hi}]")
    return v


def _float(m: Mapping, k: str, lo: float = -math.inf, hi: float = math.inf, allow_none: bool = False) -> float | None:
    v = m[k]
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MessageError("field", f"{k}: expected a number, got {type(v).__name__}")
    v = float(v)
    if not math.isfinite(v):
        raise MessageError("nonfinite", f"{k}: {v}")
    if not lo <= v <= hi:
        raise MessageError("range", f"{k}: {v} is outside [{lo}, {hi}]")
    return v


def _bool(m: Mapping, k: str) -> bool:
    v = m[k]
    if not isinstance(v, bool):
        raise MessageError("field", f"{k}: expected true or false, got {type(v).__name__}")
    return v


def _str(m: Mapping, k: str, max_len: int = 256) -> str:
    v = m[k]
    if not isinstance(v, str):
        raise MessageError("field", f"{k}: expected a string, got {type(v).__name__}")
    if len(v) > max_len:
        raise MessageError("range", f"{k}: {len(v)} characters")
    return v


def _map(m: Mapping, k: str) -> dict:
    v = m[k]
    if not isinstance(v, dict):
        raise MessageError("field", f"{k}: expected a map, got {type(v).__name__}")
    return v


def check_name(name: Any, what: str = "worker") -> str:
    """A worker (or run) name: letters, digits, `_ . -`, at most 128 characters."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise MessageError("field", f"{what}: {str(name)[:40]!r} is not a valid name")
    return name


def _get_array(m: Mapping, k: str, dtypes: tuple[str, ...], ndim: int, finite: bool = True,
               max_abs: float | None = None) -> np.ndarray:
    """Field `k` as a writable numpy array, after every check."""
    encoded = m[k]
    if not isinstance(encoded, dict) or set(encoded) != {"dtype", "shape", "bytes"}:
        raise MessageError("field", f"{k}: expected an array map {{dtype, shape, bytes}}")
    dtype, shape, buf = encoded["dtype"], encoded["shape"], encoded["bytes"]
    if dtype not in dtypes:
        raise MessageError("dtype", f"{k}: dtype {str(dtype)[:20]!r}, expected {' or '.join(dtypes)}")
    if not isinstance(shape, list) or len(shape) != ndim or not all(
            isinstance(s, int) and not isinstance(s, bool) and 0 <= s < _MAX_INT for s in shape):
        raise MessageError("shape", f"{k}: shape {str(shape)[:60]} is not {ndim} sizes")
    if not isinstance(buf, bytes):
        raise MessageError("field", f"{k}: bytes is a {type(buf).__name__}")
    dt = np.dtype(_DTYPES[dtype]).newbyteorder("<")
    count = math.prod(shape)
    if count * dt.itemsize != len(buf):
        raise MessageError("shape", f"{k}: shape {shape} needs {count * dt.itemsize} bytes, got {len(buf)}")
    a = np.frombuffer(buf, dtype=dt).reshape(shape).astype(dt.newbyteorder("="), copy=True)
    if a.dtype.kind == "f":
        if finite and not np.isfinite(a).all():
            raise MessageError("nonfinite", f"{k}: {int((~np.isfinite(a)).sum())} values are NaN or infinite")
        if max_abs is not None and a.size and float(np.abs(a).max()) > max_abs:
            raise MessageError("range", f"{k}: |value| {float(np.abs(a).max()):.3g} is above {max_abs:g}")
    return a


def _shape(a: np.ndarray, k: str, shape: tuple[int, ...]) -> None:
    if a.shape != tuple(shape):
        raise MessageError("shape", f"{k}: shape {list(a.shape)}, expected {list(shape)}")


def _index(a: np.ndarray, k: str, hi: int) -> None:
    if a.size and (int(a.min()) < 0 or int(a.max()) >= hi):
        raise MessageError("range", f"{k}: index outside [0, {hi})")


def check_version(version: int, current: int) -> int:
    """The lag `current - version` of a sample; a version from the future is an error."""
    if version > current:
        raise MessageError("version", f"version {version} is newer than the current {current}")
    return current - version


# ------------------------------------------------------------------------------ rollout
_EPISODE_FIELDS = {"ep_return": ("float32",), "ep_gates": ("int64",), "ep_laps": ("int64",),
                   "ep_crashed": ("bool",), "ep_success": ("bool",)}


@dataclass
class RolloutArrays:
    """One rollout as it travels: the fields of agileflight.rl.ppo.Rollout as numpy arrays."""

    obs: np.ndarray  # [T, N, D] float32, raw observations
    actions: np.ndarray  # [T, N, A] float32, sampled actions
    logp: np.ndarray  # [T, N] float32, behaviour log-probabilities
    rewards: np.ndarray  # [T, N] float32
    terminated: np.ndarray  # [T, N] bool
    truncated: np.ndarray  # [T, N] bool
    last_obs: np.ndarray  # [N, D] float32
    trunc_t: np.ndarray  # [K] int64
    trunc_n: np.ndarray  # [K] int64
    trunc_obs: np.ndarray  # [K, D] float32
    version: int  # policy version that acted
    hidden_h: np.ndarray | None = None  # LSTM actor: [N, H] float32, h as the rollout starts
    hidden_c: np.ndarray | None = None  # LSTM actor: [N, H] float32, c as the rollout starts
    starts: np.ndarray | None = None  # LSTM actor: [T, N] bool, the steps that begin an episode
    images: np.ndarray | None = None  # CNN actor: [T, N, H, W] uint8, the image beside obs[t]

    @property
    def hidden(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(h, c) as Rollout.hidden, or None."""
        return None if self.hidden_h is None else (self.hidden_h, self.hidden_c)


@dataclass
class RolloutMessage:
    worker: str
    seq: int
    version: int
    learner_life: str  # the learner life whose weights acted
    sent_at: float
    slots: np.ndarray  # [N] global slot numbers (task manager's)
    task_ids: np.ndarray  # [N]
    rollout: RolloutArrays
    episodes: dict  # ep_return, ep_gates, ep_laps, ep_crashed, ep_success [E], lap_times [L]
    timing: dict  # the worker's seconds per phase of its last loop
    size: int = 0  # bytes on the wire


def episodes_to_arrays(returns, gates, laps, crashed, success, lap_times) -> dict:
    """Finished-episode lists (EpisodeStats' fields) as the arrays a rollout carries."""
    return {"ep_return": np.asarray(returns, np.float32), "ep_gates": np.asarray(gates, np.int64),
            "ep_laps": np.asarray(laps, np.int64), "ep_crashed": np.asarray(crashed, np.bool_),
            "ep_success": np.asarray(success, np.bool_), "lap_times": np.asarray(lap_times, np.float32)}


def encode_rollout(rollout, worker: str, seq: int, learner_life: str, slots, task_ids,
                   episodes: Mapping[str, Any] | None = None, timing: Mapping[str, float] | None = None,
                   sent_at: float | None = None) -> bytes:
    """`rollout`: anything with RolloutArrays' attributes (numpy arrays or torch tensors). The
    optional fields travel only when set: `hidden` (h, c) and `starts` of an LSTM actor,
    `images` (uint8) of a CNN actor; an MLP rollout has none."""
    r = rollout
    ep = dict(episodes or episodes_to_arrays([], [], [], [], [], []))
    extra = {}
    hidden = getattr(r, "hidden", None)
    if hidden is not None:
        extra["hidden_h"] = _array(_np(hidden[0]).astype(np.float32))
        extra["hidden_c"] = _array(_np(hidden[1]).astype(np.float32))
    if getattr(r, "starts", None) is not None:
        extra["starts"] = _array(_np(r.starts).astype(np.bool_))
    if getattr(r, "images", None) is not None:
        images = _np(r.images)
        if images.dtype != np.uint8:
            raise ValueError(f"images: a rollout's images are uint8, got {images.dtype}")
        extra["images"] = _array(images)
    return pack("rollout/1", {
        "worker": worker, "seq": int(seq), "version": int(r.version), "learner_life": learner_life,
        "sent_at": float(time.time() if sent_at is None else sent_at),
        "slots": _array(_np(slots).astype(np.int64)), "task_ids": _array(_np(task_ids).astype(np.int64)),
        "obs": _array(_np(r.obs)), "actions": _array(_np(r.actions)), "logp": _array(_np(r.logp)),
        "rewards": _array(_np(r.rewards)), "terminated": _array(_np(r.terminated)),
        "truncated": _array(_np(r.truncated)), "last_obs": _array(_np(r.last_obs)),
        "trunc_t": _array(_np(r.trunc_t).astype(np.int64)), "trunc_n": _array(_np(r.trunc_n).astype(np.int64)),
        "trunc_obs": _array(_np(r.trunc_obs)),
        "episodes": {k: _array(_np(v)) for k, v in ep.items()},
        "timing": {str(k): float(v) for k, v in (timing or {}).items()},
        **extra,
    })


_RECURRENT_FIELDS = ("hidden_h", "hidden_c", "starts")


def decode_rollout(data: bytes, limits: Limits | None = None) -> RolloutMessage:
    limits = limits or Limits()
    m = unpack(data, "rollout/1", limits)
    arrays = ("slots", "task_ids", "obs", "actions", "logp", "rewards", "terminated", "truncated",
              "last_obs", "trunc_t", "trunc_n", "trunc_obs")
    _fields(m, ("worker", "seq", "version", "learner_life", "sent_at", "episodes", "timing") + arrays,
            _RECURRENT_FIELDS + ("images",))
    _fits_actor(m, limits)
    worker = check_name(m["worker"])
    seq, version = _int(m, "seq"), _int(m, "version")
    learner_life = _str(m, "learner_life", 64)
    sent_at = _float(m, "sent_at", 0.0)
    big = limits.max_abs
    obs = _get_array(m, "obs", ("float32",), 3, max_abs=big)
    T, N, D = obs.shape
    if T < 1 or N < 1:
        raise MessageError("shape", f"obs: empty rollout {list(obs.shape)}")
    if D != limits.obs_dim:
        raise MessageError("shape", f"obs: {D} values per observation, expected {limits.obs_dim}")
    if limits.steps is not None and T != limits.steps:
        raise MessageError("shape", f"obs: {T} steps, the run's rollouts have {limits.steps}")
    if N > limits.max_slots:
        raise MessageError("shape", f"obs: {N} slots is more than {limits.max_slots}")
    A = limits.act_dim
    act = _get_array(m, "actions", ("float32",), 3, max_abs=big)
    _shape(act, "actions", (T, N, A))
    logp = _get_array(m, "logp", ("float32",), 2, max_abs=big)
    _shape(logp, "logp", (T, N))
    rew = _get_array(m, "rewards", ("float32",), 2, max_abs=big)
    _shape(rew, "rewards", (T, N))
    term = _get_array(m, "terminated", ("bool",), 2)
    _shape(term, "terminated", (T, N))
    trunc = _get_array(m, "truncated", ("bool",), 2)
    _shape(trunc, "truncated", (T, N))
    if bool((term & trunc).any()):
        raise MessageError("range", "a step is both terminated and truncated")
    last = _get_array(m, "last_obs", ("float32",), 2, max_abs=big)
    _shape(last, "last_obs", (N, D))
    tt = _get_array(m, "trunc_t", ("int64",), 1)
    tn = _get_array(m, "trunc_n", ("int64",), 1)
    to = _get_array(m, "trunc_obs", ("float32",), 2, max_abs=big)
    K = tt.shape[0]
    _shape(tn, "trunc_n", (K,))
    _shape(to, "trunc_obs", (K, D))
    _index(tt, "trunc_t", T)
    _index(tn, "trunc_n", N)
    if K != int(trunc.sum()) or (K and not bool(trunc[tt, tn].all())):
        raise MessageError("range", "trunc_t/trunc_n do not list exactly the truncated steps")
    slots = _get_array(m, "slots", ("int64",), 1)
    _shape(slots, "slots", (N,))
    _index(slots, "slots", limits.max_slots)
    if len(np.unique(slots)) != N:
        raise MessageError("range", "slots: a slot is listed twice")
    task_ids = _get_array(m, "task_ids", ("int64",), 1)
    _shape(task_ids, "task_ids", (N,))
    episodes = _decode_episodes(_map(m, "episodes"))
    timing = _decode_floats(_map(m, "timing"), "timing")
    roll = RolloutArrays(obs, act, logp, rew, term, trunc, last, tt, tn, to, version)
    if limits.hidden:
        roll.hidden_h = _get_array(m, "hidden_h", ("float32",), 2, max_abs=big)
        _shape(roll.hidden_h, "hidden_h", (N, limits.hidden))
        roll.hidden_c = _get_array(m, "hidden_c", ("float32",), 2, max_abs=big)
        _shape(roll.hidden_c, "hidden_c", (N, limits.hidden))
        roll.starts = _get_array(m, "starts", ("bool",), 2)
        _shape(roll.starts, "starts", (T, N))
        # the env resets a slot whose episode ended: the next step begins one (a new track may
        # also start one, at any step, so only this direction is checked)
        if bool(((term | trunc)[:-1] & ~roll.starts[1:]).any()):
            raise MessageError("range", "starts: a step after an episode's end is not marked as a start")
    if limits.image is not None:
        roll.images = _get_array(m, "images", ("uint8",), 4)
        _shape(roll.images, "images", (T, N, *limits.image))
    return RolloutMessage(worker, seq, version, learner_life, sent_at, slots, task_ids, roll, episodes, timing,
                          len(data))


def _fits_actor(m: dict, limits: Limits) -> None:
    """The optional fields are exactly those of the receiver's actor (kind "actor")."""
    has = {k for k in _RECURRENT_FIELDS + ("images",) if k in m}
    if limits.hidden:
        missing = [k for k in _RECURRENT_FIELDS if k not in has]
        if missing:
            raise MessageError("actor", f"rollout without {'/'.join(missing)}: this learner's actor is an LSTM, "
                               "its rollouts carry its state (hidden_h, hidden_c) and the episode starts")
    elif has & set(_RECURRENT_FIELDS):
        raise MessageError("actor", f"rollout with {'/'.join(sorted(has & set(_RECURRENT_FIELDS)))}: "
                           "this learner's actor is not recurrent")
    if limits.image is not None and "images" not in has:
        raise MessageError("actor", "rollout without images: this learner's actor is a CNN, its rollouts carry "
                           f"the uint8 images [T, N, {limits.image[0]}, {limits.image[1]}] it acted on")
    if limits.image is None and "images" in has:
        raise MessageError("actor", "rollout with images: this learner's actor is not a CNN")


def _decode_episodes(ep: dict) -> dict:
    _fields({"schema": "rollout/1", **ep}, tuple(_EPISODE_FIELDS) + ("lap_times",))
    out = {k: _get_array(ep, k, dt, 1, max_abs=1e9) for k, dt in _EPISODE_FIELDS.items()}
    E = out["ep_return"].shape[0]
    for k in _EPISODE_FIELDS:
        _shape(out[k], f"episodes.{k}", (E,))
    out["lap_times"] = _get_array(ep, "lap_times", ("float32",), 1, max_abs=1e9)
    return out


def _decode_floats(values: dict, what: str, max_items: int = 64) -> dict:
    if len(values) > max_items:
        raise MessageError("range", f"{what}: {len(values)} entries")
    out = {}
    for k in values:
        if not isinstance(k, str) or len(k) > 64:
            raise MessageError("field", f"{what}: bad key")
        out[k] = _float(values, k)
    return out


# ------------------------------------------------------------------------------ returns
@dataclass
class ReturnsMessage:
    worker: str
    seq: int
    version: int
    slots: np.ndarray  # [N]
    task_ids: np.ndarray  # [N]
    values: np.ndarray  # [N] float64: each slot's cumulative reward over the rollout
    episodes: dict  # counts over the rollout: episodes, success, crashed, laps, gates (floats)
    stats: dict  # the worker's own counters (dropped messages, timings)
    crash_rates: np.ndarray | None = None  # [N] float64 crashes per env-step (optional)


def encode_returns(worker: str, seq: int, version: int, slots, task_ids, values,
                   episodes: Mapping[str, float] | None = None, stats: Mapping[str, float] | None = None,
                   crash_rates=None) -> bytes:
    msg = {
        "worker": worker, "seq": int(seq), "version": int(version),
        "slots": _array(_np(slots).astype(np.int64)), "task_ids": _array(_np(task_ids).astype(np.int64)),
        "values": _array(_np(values).astype(np.float64)),
        "episodes": {str(k): float(v) for k, v in (episodes or {}).items()},
        "stats": {str(k): float(v) for k, v in (stats or {}).items()},
    }
    if crash_rates is not None:
        msg["crash_rates"] = _array(_np(crash_rates).astype(np.float64))
    return pack("returns/1", msg)


def decode_returns(data: bytes, limits: Limits | None = None) -> ReturnsMessage:
    limits = limits or Limits()
    m = unpack(data, "returns/1", limits)
    _fields(m, ("worker", "seq", "version", "slots", "task_ids", "values", "episodes", "stats"), ("crash_rates",))
    worker = check_name(m["worker"])
    slots = _get_array(m, "slots", ("int64",), 1)
    N = slots.shape[0]
    if N > limits.max_slots:
        raise MessageError("shape", f"slots: {N} is more than {limits.max_slots}")
    _index(slots, "slots", limits.max_slots)
    if len(np.unique(slots)) != N:
        raise MessageError("range", "slots: a slot is listed twice")
    task_ids = _get_array(m, "task_ids", ("int64",), 1)
    _shape(task_ids, "task_ids", (N,))
    values = _get_array(m, "values", ("float64",), 1, max_abs=1e9)
    _shape(values, "values", (N,))
    crash_rates = None
    if "crash_rates" in m:
        crash_rates = _get_array(m, "crash_rates", ("float64",), 1, max_abs=1.0)
        _shape(crash_rates, "crash_rates", (N,))
        if (crash_rates < 0).any():
            raise MessageError("range", "crash_rates: a rate is below 0")
    return ReturnsMessage(worker, _int(m, "seq"), _int(m, "version"), slots, task_ids, values,
                          _decode_floats(_map(m, "episodes"), "episodes"), _decode_floats(_map(m, "stats"), "stats"),
                          crash_rates)


# ------------------------------------------------------------------------------ weights
@dataclass
class WeightsMessage:
    version: int
    learner_life: str  # the learner life that published them
    done: bool  # training finished: workers stop
    published_at: float
    state: dict  # PPO.policy_state(): {"actor": {name: tensor}, "norm": {...}, "version"}
    size: int = 0


def encode_weights(policy_state: Mapping, learner_life: str, done: bool = False,
                   published_at: float | None = None) -> bytes:
    norm = policy_state["norm"]
    return pack("weights/1", {
        "version": int(policy_state["version"]), "learner_life": learner_life, "done": bool(done),
        "published_at": float(time.time() if published_at is None else published_at),
        "actor": {k: _array(_np(v)) for k, v in policy_state["actor"].items()},
        "norm": {"mean": _array(_np(norm["mean"]).astype(np.float64)), "var": _array(_np(norm["var"]).astype(np.float64)),
                 "count": float(norm["count"]), "clip": float(norm["clip"])},
    })


def decode_weights(data: bytes, template: Mapping[str, tuple[int, ...]] | None = None,
                   limits: Limits | None = None) -> WeightsMessage:
    """`template` {name: shape} is the receiver's own actor: names and shapes must match it."""
    import torch

    limits = limits or Limits()
    m = unpack(data, "weights/1", limits)
    _fields(m, ("version", "learner_life", "done", "published_at", "actor", "norm"))
    version = _int(m, "version")
    learner_life = _str(m, "learner_life", 64)
    actor_in = _map(m, "actor")
    if template is not None and set(actor_in) != set(template):
        extra = sorted(set(map(str, actor_in)) ^ set(template))
        raise MessageError("field", f"actor: parameters differ from this actor's ({extra[0][:40]!r})")
    actor = {}
    for k in actor_in:
        if not isinstance(k, str) or len(k) > 128:
            raise MessageError("field", "actor: bad parameter name")
        shape = None if template is None else tuple(template[k])
        raw_shape = actor_in[k].get("shape") if isinstance(actor_in[k], dict) else None
        ndim = len(shape) if shape is not None else (
            len(raw_shape) if isinstance(raw_shape, list) and len(raw_shape) <= 4 else 1)
        a = _get_array(actor_in, k, ("float32",), ndim, max_abs=1e6)
        if shape is not None:
            _shape(a, f"actor.{k}", shape)
        actor[k] = torch.from_numpy(a)
    norm_in = _map(m, "norm")
    _fields({"schema": "weights/1", **norm_in}, ("mean", "var", "count", "clip"))
    mean = _get_array(norm_in, "mean", ("float64",), 1, max_abs=1e9)
    var = _get_array(norm_in, "var", ("float64",), 1, max_abs=1e18)
    _shape(mean, "norm.mean", (limits.obs_dim,))
    _shape(var, "norm.var", (limits.obs_dim,))
    if bool((var < 0).any()):
        raise MessageError("range", "norm.var: negative variance")
    norm = {"mean": torch.from_numpy(mean), "var": torch.from_numpy(var),
            "count": _float(norm_in, "count", 0.0), "clip": _float(norm_in, "clip", 1e-6)}
    state = {"actor": actor, "norm": norm, "version": version}
    return WeightsMessage(version, learner_life, _bool(m, "done"), _float(m, "published_at", 0.0), state, len(data))


# ------------------------------------------------------------------------------ taken
def encode_taken(learner_life: str, version: int, seqs: Mapping[str, int]) -> bytes:
    """Put by the learner (life `learner_life`) as the update of `version` starts: `seqs` is
    {worker: seq of its last rollout processed}, the message's field `taken`. With max_policy_lag > 0
    a worker whose last rollout is taken collects the next one while the learner updates,
    instead of waiting for the new weights (agileflight.cluster.actor)."""
    return pack("taken/1", {"learner_life": learner_life, "version": int(version),
                            "taken": {str(k): int(v) for k, v in seqs.items()}})


def decode_taken(data: bytes, limits: Limits | None = None) -> tuple[str, int, dict[str, int]]:
    """(the learner life, version of the update that starts, {worker: seq of its last rollout taken})."""
    limits = limits or Limits()
    m = unpack(data, "taken/1", limits)
    _fields(m, ("learner_life", "version", "taken"))
    seqs_in = _map(m, "taken")
    if len(seqs_in) > limits.max_slots:
        raise MessageError("size", f"taken: {len(seqs_in)} workers")
    seqs = {}
    for k in seqs_in:
        check_name(k)
        seqs[k] = _int(seqs_in, k)
    return _str(m, "learner_life", 64), _int(m, "version"), seqs


# ------------------------------------------------------------------------------ assign / hello
@dataclass
class AssignMessage:
    worker: str
    full: bool  # True: these are all the worker's slots (replace); False: some of them switched
    slots: np.ndarray
    task_ids: np.ndarray
    tracks: list  # [N] agileflight.tracks.track.Track


def encode_assign(worker: str, full: bool, slots, task_ids, tracks) -> bytes:
    from agileflight.tracks.io import track_to_dict

    return pack("assign/1", {"worker": worker, "full": bool(full),
                             "slots": _array(np.asarray(slots, np.int64)),
                             "task_ids": _array(np.asarray(task_ids, np.int64)),
                             "tracks": [track_to_dict(t) for t in tracks]})


def decode_assign(data: bytes, limits: Limits | None = None) -> AssignMessage:
    from agileflight.config import ConfigError
    from agileflight.tracks.io import track_from_dict

    limits = limits or Limits()
    m = unpack(data, "assign/1", limits)
    _fields(m, ("worker", "full", "slots", "task_ids", "tracks"))
    worker = check_name(m["worker"])
    slots = _get_array(m, "slots", ("int64",), 1)
    N = slots.shape[0]
    _index(slots, "slots", limits.max_slots)
    if len(np.unique(slots)) != N:
        raise MessageError("range", "slots: a slot is listed twice")
    task_ids = _get_array(m, "task_ids", ("int64",), 1)
    _shape(task_ids, "task_ids", (N,))
    raw = m["tracks"]
    if not isinstance(raw, list) or len(raw) != N:
        raise MessageError("shape", f"tracks: expected a list of {N} tracks")
    tracks = []
    for i, track_map in enumerate(raw):
        try:
            t = track_from_dict(track_map, where=f"tracks[{i}]")
        except (ConfigError, ValueError, TypeError, KeyError) as e:
            raise MessageError("field", f"tracks[{i}]: {str(e)[:120]}") from None
        if not 1 <= t.num_gates <= limits.max_gates:
            raise MessageError("range", f"tracks[{i}]: {t.num_gates} gates (at most {limits.max_gates})")
        tracks.append(t)
    return AssignMessage(worker, _bool(m, "full"), slots, task_ids, tracks)


def encode_hello(worker: str, slots: int) -> bytes:
    return pack("hello/1", {"worker": worker, "slots": int(slots)})


def decode_hello(data: bytes, limits: Limits | None = None) -> tuple[str, int]:
    limits = limits or Limits()
    m = unpack(data, "hello/1", limits)
    _fields(m, ("worker", "slots"))
    return check_name(m["worker"]), _int(m, "slots", 1, limits.max_slots)


# ------------------------------------------------------------------------------ config
def encode_config(run: str, config: Mapping, learner_life: str) -> bytes:
    return pack("config/1", {"run": run, "config": dict(config), "learner_life": learner_life})


def decode_config(data: bytes, limits: Limits | None = None):
    """(run, ClusterRunConfig, the learner life); a config that does not type-check is a bad message."""
    from agileflight.cluster.run_config import ClusterRunConfig
    from agileflight.config import ConfigError, from_dict

    m = unpack(data, "config/1", limits)
    _fields(m, ("run", "config", "learner_life"))
    run = check_name(m["run"], "run")
    try:
        cfg = from_dict(ClusterRunConfig, _map(m, "config"), "config")
    except ConfigError as e:
        raise MessageError("field", str(e)[:200]) from None
    return run, cfg, _str(m, "learner_life", 64)


# ------------------------------------------------------------------------------ status, checkpoint, error
def _plain(v: Any, depth: int = 0) -> Any:
    """JSON-able values: numpy scalars as Python ones, non-finite floats as None."""
    if depth > 32:
        raise ValueError("status nests too deep")
    if isinstance(v, Mapping):
        return {str(k): _plain(x, depth + 1) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x, depth + 1) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist(), depth + 1)
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return str(v)


def encode_status(schema: str, status: Mapping) -> bytes:
    assert schema in ("learner_status/1", "tm_status/1")
    return pack(schema, {"status": _plain(status)})


def decode_status(data: bytes, schema: str, limits: Limits | None = None) -> dict:
    m = unpack(data, schema, limits)
    _fields(m, ("status",))
    return _map(m, "status")


def encode_checkpoint(version: int, which: str, metric: float | None, blob: bytes) -> bytes:
    return pack("checkpoint/1", {"version": int(version), "which": str(which),
                                 "metric": None if metric is None else float(metric), "data": bytes(blob)})


def decode_checkpoint(data: bytes, limits: Limits | None = None) -> tuple[int, str, float | None, bytes]:
    m = unpack(data, "checkpoint/1", limits)
    _fields(m, ("version", "which", "metric", "data"))
    blob = m["data"]
    if not isinstance(blob, bytes) or not blob:
        raise MessageError("field", "data: expected the checkpoint's bytes")
    return _int(m, "version"), _str(m, "which", 32), _float(m, "metric", allow_none=True), blob


def encode_error(reason: str) -> bytes:
    return pack("error/1", {"reason": str(reason)[:1000]})


def decode_error(data: bytes) -> str:
    try:
        m = unpack(data, "error/1")
        return _str(m, "reason", 1000)
    except MessageError as e:
        return f"(unreadable error reply: {e})"


# ------------------------------------------------------------------------------ dropping
@dataclass
class DropCounter:
    """Counts dropped messages by kind; warns at most once per `interval` s per kind."""

    what: str = "messages"
    interval: float = 10.0
    logger: logging.Logger = field(default_factory=lambda: log)
    counts: dict = field(default_factory=dict)
    _last: dict = field(default_factory=dict)
    _quiet: dict = field(default_factory=dict)

    def drop(self, err: MessageError | str, source: str = "", kind: str | None = None) -> None:
        kind = kind or (err.kind if isinstance(err, MessageError) else "garbage")
        self.counts[kind] = self.counts.get(kind, 0) + 1
        now = time.monotonic()
        if now - self._last.get(kind, -math.inf) >= self.interval:
            more = self._quiet.pop(kind, 0)
            tail = f" ({more} more of this kind since the last warning)" if more else ""
            self.logger.warning("dropped %s%s: %s%s", self.what, f" from {source}" if source else "", err, tail)
            self._last[kind] = now
        else:
            self._quiet[kind] = self._quiet.get(kind, 0) + 1

    @property
    def total(self) -> int:
        return sum(self.counts.values())
