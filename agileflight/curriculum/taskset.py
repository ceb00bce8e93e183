"""The training task set: slots, their tracks and reward streams, and adaptive switching.

This is the logic of Algorithm 1's inner loop, as the task manager (or the in-process
trainer) runs it. Each active slot holds one track, a flatness rule fed with the slot's
cumulative rollout reward once per policy iteration, and a task id. Per value: p_switch from
the rule, one Bernoulli draw, and on a switch a new track from the source (a `TrackPool` kept
full in the background, so no iteration waits for generation) and a fresh stream. With
`replay` (agileflight/curriculum/replay.py), tracks switched out while the slot still crashed
on them may come back as later new tracks.

Slots are numbered; `release()` frees some (a worker left) and `assign(n)` fills free ones
first, then new numbers. A free slot keeps nothing. The whole state is plain JSON
(`state_dict()` / `load_state_dict()`), and `log_path` (tasks.jsonl) gets one line per event.
"""
from __future__ import annotations

import math
import threading
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Protocol, Sequence

import numpy as np

from agileflight.curriculum.flatness import FlatnessRule, NeverSwitch, SwitchingConfig
from agileflight.curriculum.flatness import rule_factory as config_rule_factory
from agileflight.curriculum.pool import FixedTracks
from agileflight.curriculum.replay import FailedTracks, ReplayConfig
from agileflight.tracks.io import track_from_dict, track_to_dict
from agileflight.tracks.track import Track
from agileflight.curriculum.events import append_event

__all__ = ["TaskSet", "TrackSource", "track_to_dict", "track_from_dict"]  # the codec is agileflight.tracks.io's


class TrackSource(Protocol):
    """Where new tracks come from: `TrackPool` or `FixedTracks`."""

    tracks_generated: int

    def get(self) -> Track: ...
    def state_dict(self) -> dict: ...
    def load_state_dict(self, state: dict) -> None: ...


# -- the task set ------------------------------------------------------------------------------
@dataclass
class _Slot:
    rule: FlatnessRule
    track: Track | None = None
    task_id: int = -1
    assigned_at: int = 0   # iteration the current track was assigned
    crash_rates: deque = field(default_factory=deque)  # crashes per env-step, the track's last values
    replays: int = 0       # times the current track has been replayed


class TaskSet:
    """N slots with one track and one reward stream each; switches tracks when flat.

    rule_factory() makes a fresh flatness rule for a slot; source.get() a new track; the
    Bernoulli draws use numpy's PCG64 seeded with rng_seed. Slots 0..num_slots-1 are active
    from the start and get their tracks on the first `initial_tracks()` (or `step()`).
    `replay` (p > 0) turns on failed-track replay; step() then needs each slot's crash rate.
    """

    def __init__(self, num_slots: int, rule_factory: Callable[[], FlatnessRule], pool: TrackSource,
                 rng_seed: int = 0, log_path: str | Path | None = None,
                 replay: ReplayConfig | None = None) -> None:
        if num_slots < 0:
            raise ValueError(f"num_slots must be >= 0, got {num_slots}")
        self.rule_factory = rule_factory
        self.source = pool
        self.rng = np.random.Generator(np.random.PCG64(rng_seed))
        self.log_path = None if log_path is None else Path(log_path)
        self._lock = threading.RLock()
        self.replay = FailedTracks(replay or ReplayConfig())
        self._slots: list[_Slot | None] = [_Slot(rule_factory()) for _ in range(num_slots)]
        self.iteration = 0
        self.switches = 0
        self.tasks_seen = 0
        self.stale_returns = 0     # values for a task the slot no longer runs (dropped)
        self.ignored_returns = 0   # values for free or unknown slots, or not finite (dropped)
        self._next_task_id = 0

    # -- construction helpers -------------------------------------------------------------
    @classmethod
    def from_config(cls, cfg: SwitchingConfig, num_slots: int, pool: TrackSource,
                    log_path: str | Path | None = None, replay: ReplayConfig | None = None) -> "TaskSet":
        return cls(num_slots, config_rule_factory(cfg), pool, rng_seed=cfg.seed, log_path=log_path, replay=replay)

    @classmethod
    def fixed(cls, tracks: Sequence[Track] | Track, num_slots: int | None = None,
              log_path: str | Path | None = None) -> "TaskSet":
        """Never switching, slot i on tracks[i % len(tracks)]: the single-track (ST) baseline."""
        tracks = [tracks] if isinstance(tracks, Track) else list(tracks)
        n = len(tracks) if num_slots is None else num_slots
        return cls(n, NeverSwitch, FixedTracks(tracks), rng_seed=0, log_path=log_path)

    # -- slots ----------------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        """Slot numbers in use or free: arrays passed to step() have this length."""
        return len(self._slots)

    @property
    def active_slots(self) -> list[int]:
        return [i for i, s in enumerate(self._slots) if s is not None]

    @property
    def free_slots(self) -> list[int]:
        return [i for i, s in enumerate(self._slots) if s is None]

    def track(self, slot: int) -> Track | None:
        s = self._get(slot)
        return None if s is None else s.track

    def task_id(self, slot: int) -> int | None:
        """The id of the slot's current task: workers echo it so stale returns are dropped."""
        s = self._get(slot)
        return None if s is None else s.task_id

    def rule(self, slot: int) -> FlatnessRule | None:
        s = self._get(slot)
        return None if s is None else s.rule

    def current_tracks(self) -> dict[int, Track]:
        with self._lock:
            self._fill()
            return {i: s.track for i, s in enumerate(self._slots) if s is not None}

    def initial_tracks(self) -> list[Track]:
        """The track of every active slot, in slot order (drawn on the first call)."""
        return list(self.current_tracks().values())

    def assign(self, n: int) -> list[tuple[int, Track]]:
        """Activate n slots (free numbers first, lowest first), each with a new track and stream."""
        with self._lock:
            out = []
            free = self.free_slots
            for _ in range(n):
                if free:
                    i = free.pop(0)
                    self._slots[i] = _Slot(self.rule_factory())
                else:
                    i = len(self._slots)
                    self._slots.append(_Slot(self.rule_factory()))
                self._new_task(i)
                out.append((i, self._slots[i].track))
            return out

    def release(self, slots: Iterable[int]) -> None:
        """Free slots (their worker left): their track, stream and rule are dropped."""
        with self._lock:
            for i in slots:
                s = self._get(i)
                if s is None:
                    continue
                self._log({"event": "release", "iteration": self.iteration, "slot": i,
                           "old": None if s.track is None else s.track.name, "new": None,
                           "p_switch": s.rule.p_switch, "task_id": s.task_id, "length": s.rule.length})
                self._slots[i] = None

    # -- the per-iteration step --------------------------------------------------------------
    def step(self, iteration: int, slot_returns: np.ndarray | Mapping[int, float],
             task_ids: np.ndarray | Mapping[int, int] | None = None,
             crash_rates: np.ndarray | Mapping[int, float] | None = None) -> dict[int, Track]:
        """Feed one value per slot; returns {slot: new track} for the slots that switched.

        slot_returns: an array of length `capacity` (NaN: no value for that slot) or a mapping
        {slot: value} for some slots (one worker's). task_ids, if given, says which task each
        value was earned on; values for a task the slot no longer runs are dropped. Slots are
        processed in increasing order, one Bernoulli draw per accepted value. crash_rates, in
        the same form: each slot's crashes per env-step over the rollout, which replay ranks
        switched-out tracks by (ignored without replay).
        """
        with self._lock:
            self._fill()
            self.iteration = int(iteration)
            items = self._items(slot_returns, "slot_returns")
            ids = None if task_ids is None else dict(self._items(task_ids, "task_ids"))
            if self.replay.enabled and crash_rates is None:
                raise ValueError("failed-track replay needs each slot's crash rate: pass crash_rates")
            crashes = dict(self._items(crash_rates, "crash_rates")) if self.replay.enabled else {}
            switched: dict[int, Track] = {}
            for i, value in sorted(items):
                s = self._get(i)
                if s is None or not math.isfinite(value):
                    self.ignored_returns += 1
                    continue
                if ids is not None and math.isfinite(ids.get(i, math.nan)) and int(ids[i]) != s.task_id:
                    self.stale_returns += 1
                    continue
                p = s.rule.update(value)
                rate = crashes.get(i, math.nan)
                if math.isfinite(rate):
                    s.crash_rates.append(rate)  # a deque of the window's length: the oldest drops out
                if self.rng.random() < p:
                    old, length = s.track, s.rule.length
                    self.switches += 1
                    failed = None
                    if self.replay.enabled and s.crash_rates:
                        failed = 1000.0 * float(np.mean(s.crash_rates))
                        self.replay.offer(old, failed, s.replays)
                    self._new_task(i, old=old, p=p, length=length, crash_rate=failed)
                    switched[i] = s.track
            return switched

    @property
    def p_switch(self) -> np.ndarray:
        """[capacity] each slot's current p_switch (NaN for free slots)."""
        with self._lock:
            return np.array([np.nan if s is None else s.rule.p_switch for s in self._slots])

    def stats(self) -> dict:
        """Counts and per-slot status, plain JSON."""
        with self._lock:
            active = [(i, s) for i, s in enumerate(self._slots) if s is not None]
            ps = np.array([s.rule.p_switch for _, s in active], dtype=np.float64)
            src = self.source.stats() if hasattr(self.source, "stats") else {}
            return {
                "iteration": self.iteration,
                "active_slots": len(active),
                "free_slots": self.capacity - len(active),
                "switches": self.switches,
                "tasks_seen": self.tasks_seen,
                "tracks_generated": int(getattr(self.source, "tracks_generated", 0)),
                "stale_returns": self.stale_returns,
                "ignored_returns": self.ignored_returns,
                "p_switch": {
                    "mean": float(ps.mean()) if len(ps) else None,
                    "min": float(ps.min()) if len(ps) else None,
                    "max": float(ps.max()) if len(ps) else None,
                },
                "slots": [
                    {"slot": i, "track": None if s.track is None else s.track.name,
                     "task_id": s.task_id, "length": s.rule.length, "p_switch": s.rule.p_switch,
                     "trend": s.rule.trend, "assigned_at": s.assigned_at}
                    for i, s in active
                ],
                "source": src,
                **({"replay": self.replay.stats()} if self.replay.enabled else {}),
            }

    # -- persistence ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Everything needed to resume: slots (track, rule state, task id), counters, the RNG
        state and the source's position. Plain JSON."""
        with self._lock:
            slots = []
            for s in self._slots:
                if s is None:
                    slots.append(None)
                    continue
                slots.append({"track": None if s.track is None else track_to_dict(s.track),
                              "rule": s.rule.state_dict(), "task_id": s.task_id,
                              "assigned_at": s.assigned_at, "crash_rates": list(s.crash_rates),
                              "replays": s.replays})
            return {
                "version": 1,
                "slots": slots,
                "rng": self.rng.bit_generator.state,
                "source": self.source.state_dict(),
                "iteration": self.iteration,
                "switches": self.switches,
                "tasks_seen": self.tasks_seen,
                "next_task_id": self._next_task_id,
                "stale_returns": self.stale_returns,
                "ignored_returns": self.ignored_returns,
                "replay": self.replay.state_dict(),
            }

    def load_state_dict(self, state: Mapping) -> None:
        """Restore from state_dict(); the rule kind must match rule_factory's (else ValueError)."""
        if state.get("version") != 1:
            raise ValueError(f"task set state version {state.get('version')!r} is not supported")
        with self._lock:
            slots: list[_Slot | None] = []
            for d in state["slots"]:
                if d is None:
                    slots.append(None)
                    continue
                rule = self.rule_factory()
                rule.load_state_dict(d["rule"])
                track = None if d["track"] is None else track_from_dict(d["track"])
                slots.append(_Slot(rule, track, int(d["task_id"]), int(d["assigned_at"]),
                                   deque(d.get("crash_rates", []), maxlen=self.replay.cfg.window),
                                   int(d.get("replays", 0))))
            self._slots = slots
            self.rng.bit_generator.state = state["rng"]
            self.source.load_state_dict(state["source"])
            self.iteration = int(state["iteration"])
            self.switches = int(state["switches"])
            self.tasks_seen = int(state["tasks_seen"])
            self._next_task_id = int(state["next_task_id"])
            self.stale_returns = int(state.get("stale_returns", 0))
            self.ignored_returns = int(state.get("ignored_returns", 0))
            if "replay" in state:  # older checkpoints: an empty buffer
                self.replay.load_state_dict(state["replay"])

    def close(self) -> None:
        """Stop the source's background generator, if it has one."""
        close = getattr(self.source, "close", None)
        if close is not None:
            close()

    # -- internals -------------------------------------------------------------------------------
    def _get(self, slot: int) -> _Slot | None:
        return self._slots[slot] if 0 <= slot < len(self._slots) else None

    def _fill(self) -> None:
        for i, s in enumerate(self._slots):
            if s is not None and s.track is None:
                self._new_task(i)

    def _new_task(self, i: int, old: Track | None = None, p: float | None = None,
                  length: int | None = None, crash_rate: float | None = None) -> None:
        s = self._slots[i]
        replayed = self.replay.draw(self.rng) if self.replay.enabled else None
        s.track, s.replays = replayed if replayed is not None else (self.source.get(), 0)
        s.crash_rates = deque(maxlen=self.replay.cfg.window)
        s.rule.reset()
        s.task_id = self._next_task_id
        s.assigned_at = self.iteration
        self._next_task_id += 1
        self.tasks_seen += 1
        record = {"event": "switch" if old is not None else "assign", "iteration": self.iteration,
                  "slot": i, "old": None if old is None else old.name, "new": s.track.name,
                  "p_switch": p, "task_id": s.task_id, "length": length}
        if self.replay.enabled:
            record.update(crash_rate=crash_rate, replays=s.replays)
        self._log(record)

    def _items(self, values, what: str) -> list[tuple[int, float]]:
        if isinstance(values, Mapping):
            return [(int(k), float(v)) for k, v in values.items()]
        arr = np.asarray(values, dtype=np.float64).reshape(-1)
        if len(arr) != len(self._slots):
            raise ValueError(f"{what}: expected {len(self._slots)} values (capacity), got {len(arr)}")
        return list(enumerate(arr.tolist()))

    def _log(self, record: dict) -> None:
        append_event(self.log_path, record)
