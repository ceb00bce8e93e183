"""Track sources for the task set: a pool kept full by a background generator, and a fixed list.

A switch must never wait for the spline generator, so `TrackPool` generates ahead in a
daemon thread. The order is deterministic all the same: tracks are handed out in seed order
(seed_start, seed_start + 1, ...), whichever thread built them, skipping the seeds whose
track is excluded (the test set) or whose generation raised (a generator that gives up on a
seed gives up on it every time). When the pool is empty `get()` builds the next seed itself
(counted in `generated_sync`); a background result for a seed already handed out is dropped.
"""
from __future__ import annotations

import threading
from typing import Callable, Iterable

from agileflight.tracks.track import Track

__all__ = ["TrackPool", "FixedTracks", "excluding"]

MakeTrack = Callable[[int], Track]

_REJECTED = object()
_FAILED = object()


def excluding(tracks: Iterable[Track], decimals: int = 1) -> Callable[[Track], bool]:
    """An `exclude` predicate: True for a track whose gate layout matches one of `tracks`.

    Layouts are compared by `Track.key(decimals)` (gate centres rounded to `decimals` m), so a
    regenerated copy of a test track is caught even under another name.
    """
    keys = {t.key(decimals) for t in tracks}
    return lambda track: track.key(decimals) in keys


class TrackPool:
    """Tracks `make_track(seed)` for seeds from `seed_start` on, `size` of them built ahead.

    exclude(track) -> True rejects a track (the test set: test tracks are never drawn).
    Counters (work done, so they depend on thread timing): tracks_generated (make_track calls
    that returned, any thread), tracks_rejected, tracks_failed (make_track raised; the last
    exception is `error`), generated_sync (get() calls that found the pool empty),
    tracks_served. After `max_consecutive_rejects` skipped seeds in a row get() raises.
    """

    max_consecutive_rejects = 1000

    def __init__(self, make_track: MakeTrack, size: int = 32, seed_start: int = 0,
                 exclude: Callable[[Track], bool] | None = None, start: bool = True) -> None:
        if size < 1:
            raise ValueError(f"pool size must be >= 1, got {size}")
        self.make_track = make_track
        self.size = int(size)
        self.exclude = exclude
        self._cond = threading.Condition()
        self._ready: dict[int, object] = {}   # seed -> Track, _REJECTED or _FAILED
        self._next_out = int(seed_start)     # seed of the next track get() hands out
        self._next_gen = int(seed_start)     # next seed the background thread claims
        self._epoch = 0                      # bumped by load_state_dict: drops in-flight work
        self._stop = False
        self._error: BaseException | None = None
        self.tracks_generated = 0
        self.tracks_rejected = 0
        self.tracks_failed = 0
        self.generated_sync = 0
        self.tracks_served = 0
        self._thread: threading.Thread | None = None
        if start:
            self.start()

    # -- lifecycle ------------------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None and self._thread.is_alive():
            return
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="track-pool", daemon=True)
        self._thread.start()

    def close(self, timeout: float = 5.0) -> None:
        """Stop the background generator (a track in progress is finished, then dropped)."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def __enter__(self) -> "TrackPool":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- state ---------------------------------------------------------------------------
    @property
    def next_seed(self) -> int:
        """The seed the next get() starts from."""
        return self._next_out

    @property
    def available(self) -> int:
        """Tracks built and ready to hand out now."""
        with self._cond:
            return self._available_locked()

    @property
    def error(self) -> BaseException | None:
        """The last exception make_track raised (that seed was skipped), if any."""
        return self._error

    @property
    def running(self) -> bool:
        """Whether the background generator is alive (it stops after too many skips in a row)."""
        return self._thread is not None and self._thread.is_alive()

    def stats(self) -> dict:
        return {"next_seed": self._next_out, "available": self.available, "size": self.size,
                "running": self.running, **self._counters(),
                "error": None if self._error is None else repr(self._error)}

    def _counters(self) -> dict:
        return {"tracks_generated": self.tracks_generated, "tracks_rejected": self.tracks_rejected,
                "tracks_failed": self.tracks_failed, "generated_sync": self.generated_sync,
                "tracks_served": self.tracks_served}

    def state_dict(self) -> dict:
        return {"kind": "pool", "next_seed": self._next_out, **self._counters()}

    def load_state_dict(self, state: dict) -> None:
        """Resume at `next_seed`; tracks built ahead are rebuilt (make_track is deterministic)."""
        if state.get("kind") != "pool":
            raise ValueError(f"state is for a {state.get('kind')!r} track source, not a pool")
        with self._cond:
            self._epoch += 1
            self._ready.clear()
            self._next_out = self._next_gen = int(state["next_seed"])
            self.tracks_generated = int(state.get("tracks_generated", 0))
            self.tracks_rejected = int(state.get("tracks_rejected", 0))
            self.tracks_failed = int(state.get("tracks_failed", 0))
            self.generated_sync = int(state.get("generated_sync", 0))
            self.tracks_served = int(state.get("tracks_served", 0))
            self._cond.notify_all()

    # -- handing out -------------------------------------------------------------------------
    def get(self) -> Track:
        """The next track in seed order; builds it here only when none is ready."""
        skipped = 0
        while True:
            with self._cond:
                self._skip_unusable_locked()
                seed = self._next_out
                item = self._ready.pop(seed, None)
                if item is not None:
                    self._next_out += 1
                    self.tracks_served += 1
                    self._cond.notify_all()  # room for one more
                    return item  # type: ignore[return-value]
                epoch = self._epoch
            # empty: build `seed` here (the background thread may be on it too; first one wins)
            item = self._build(seed)
            with self._cond:
                self._count_locked(item)
                if epoch != self._epoch or self._next_out != seed:
                    continue  # handed out by another caller, or state loaded meanwhile
                self._ready.pop(seed, None)
                self._next_out += 1
                self._next_gen = max(self._next_gen, self._next_out)
                if isinstance(item, Track):
                    self.generated_sync += 1
                    self.tracks_served += 1
                    self._cond.notify_all()
                    return item
                skipped += 1
                if skipped >= self.max_consecutive_rejects:
                    raise RuntimeError(
                        f"track pool: {skipped} seeds in a row were excluded or failed "
                        f"(last error: {self._error!r})") from self._error

    def _build(self, seed: int) -> object:
        """make_track(seed), or _REJECTED (excluded) or _FAILED (it raised; kept in `error`)."""
        try:
            track = self.make_track(seed)
            if self.exclude is not None and bool(self.exclude(track)):
                return _REJECTED
            return track
        except Exception as e:  # noqa: BLE001 - a failed seed is skipped, never fatal here
            self._error = e
            return _FAILED

    def _count_locked(self, item: object) -> None:
        if item is _FAILED:
            self.tracks_failed += 1
            return
        self.tracks_generated += 1
        if item is _REJECTED:
            self.tracks_rejected += 1

    def _skip_unusable_locked(self) -> None:
        while self._next_out in self._ready and not isinstance(self._ready[self._next_out], Track):
            del self._ready[self._next_out]
            self._next_out += 1

    def _available_locked(self) -> int:
        return sum(1 for s, t in self._ready.items() if isinstance(t, Track) and s >= self._next_out)

    def _run(self) -> None:
        skipped = 0
        while True:
            with self._cond:
                while not self._stop and self._available_locked() >= self.size:
                    self._cond.wait()
                if self._stop:
                    return
                self._next_gen = max(self._next_gen, self._next_out)
                seed = self._next_gen
                self._next_gen += 1
                epoch = self._epoch
            item = self._build(seed)
            with self._cond:
                self._count_locked(item)
                if epoch != self._epoch or seed < self._next_out:
                    continue  # handed out (built by get()) or state reloaded meanwhile
                self._ready[seed] = item
                self._cond.notify_all()
            skipped = 0 if isinstance(item, Track) else skipped + 1
            if skipped >= self.max_consecutive_rejects:
                return  # get() goes on in the caller and raises there


class FixedTracks:
    """A fixed list of tracks handed out in turn (cycling): single-track and fixed-set training."""

    def __init__(self, tracks: Iterable[Track]) -> None:
        self.tracks = list(tracks)
        if not self.tracks:
            raise ValueError("FixedTracks needs at least one track")
        self._next = 0
        self.tracks_served = 0

    tracks_generated = 0

    @property
    def next_seed(self) -> int:
        return self._next

    def get(self) -> Track:
        t = self.tracks[self._next % len(self.tracks)]
        self._next += 1
        self.tracks_served += 1
        return t

    def close(self) -> None:
        pass

    def stats(self) -> dict:
        return {"next_seed": self._next, "tracks": len(self.tracks), "tracks_served": self.tracks_served,
                "tracks_generated": 0}

    def state_dict(self) -> dict:
        return {"kind": "fixed", "next": self._next, "tracks_served": self.tracks_served}

    def load_state_dict(self, state: dict) -> None:
        if state.get("kind") != "fixed":
            raise ValueError(f"state is for a {state.get('kind')!r} track source, not a fixed list")
        self._next = int(state["next"])
        self.tracks_served = int(state.get("tracks_served", 0))
