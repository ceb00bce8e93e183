"""Failed-track replay: tracks the policy still crashes on come back after they were switched out.

The flatness rules switch a track out when its reward curve goes flat. A track with one turn
the policy cannot fly goes flat too: it crashes there in every lap, the reward stops rising,
and the track leaves as if it were mastered. Replay keeps such tracks. A slot's crash rate
(crashes per env-step) is tracked over its track's last `window` values; a track switched out
at `min_crash_rate` or more enters a buffer of the `size` worst, ranked by that rate. A new task
is drawn from the buffer with probability `p` (the draw weighted by crash rate), otherwise
from the generator. A drawn track leaves the buffer and is ranked again when it is next
switched out, so one that has been learned stays out; after `max_replays` a track is dropped
for good, so that an unflyable one does not return forever. In the spirit of prioritized level
replay (Jiang et al. 2021, "Prioritized Level Replay"), with crashes as the score.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agileflight.config import require
from agileflight.tracks.io import track_from_dict, track_to_dict
from agileflight.tracks.track import Track


@dataclass
class ReplayConfig:
    """tasks.replay: p = 0 (the default, and the paper) replays nothing."""

    p: float = 0.0  # chance that a new task is a replayed failed track
    size: int = 128  # failed tracks kept, the highest crash rates
    window: int = 20  # a track's last values (iterations) its crash rate is taken over
    min_crash_rate: float = 2.0  # crashes per 1000 env-steps that make a switched-out track failed
    max_replays: int = 3  # times one track is replayed before it is dropped

    def __post_init__(self) -> None:
        require(0.0 <= self.p <= 1.0, "tasks.replay.p", f"must be in [0, 1], got {self.p}")
        require(self.size >= 1, "tasks.replay.size", f"must be >= 1, got {self.size}")
        require(self.window >= 1, "tasks.replay.window", f"must be >= 1, got {self.window}")
        require(self.min_crash_rate >= 0, "tasks.replay.min_crash_rate", f"must be >= 0, got {self.min_crash_rate}")
        require(self.max_replays >= 1, "tasks.replay.max_replays", f"must be >= 1, got {self.max_replays}")


class FailedTracks:
    """The buffer: (track, crashes per 1000 env-steps, times replayed), the worst `size` kept."""

    def __init__(self, cfg: ReplayConfig) -> None:
        self.cfg = cfg
        self.entries: list[tuple[Track, float, int]] = []
        self.offered = self.kept = self.replayed = self.dropped = 0

    @property
    def enabled(self) -> bool:
        return self.cfg.p > 0

    def offer(self, track: Track, crash_rate: float, replays: int) -> bool:
        """A switched-out track with its recent crash rate (per 1000 env-steps); True if kept."""
        self.offered += 1
        if crash_rate < self.cfg.min_crash_rate or not np.isfinite(crash_rate):
            return False
        if replays >= self.cfg.max_replays:
            self.dropped += 1
            return False
        if len(self.entries) >= self.cfg.size:
            worst = min(range(len(self.entries)), key=lambda i: self.entries[i][1])
            if self.entries[worst][1] >= crash_rate:
                return False
            self.entries.pop(worst)
        self.entries.append((track, float(crash_rate), int(replays)))
        self.kept += 1
        return True

    def draw(self, rng: np.random.Generator) -> tuple[Track, int] | None:
        """With probability p a failed track (weighted by crash rate) and its replay count, taken
        out of the buffer; else None (the caller takes a new track). One or two draws of rng."""
        if not self.entries or rng.random() >= self.cfg.p:
            return None
        w = np.array([e[1] for e in self.entries], dtype=np.float64)
        i = int(rng.choice(len(self.entries), p=w / w.sum() if w.sum() > 0 else None))  # all 0: uniform
        track, _, replays = self.entries.pop(i)
        self.replayed += 1
        return track, replays + 1

    def stats(self) -> dict:
        rates = [e[1] for e in self.entries]
        return {"size": len(self.entries), "offered": self.offered, "kept": self.kept,
                "replayed": self.replayed, "dropped": self.dropped,
                "crash_rate_mean": float(np.mean(rates)) if rates else None}

    def state_dict(self) -> dict:
        return {"entries": [[track_to_dict(t), r, n] for t, r, n in self.entries],
                "counts": [self.offered, self.kept, self.replayed, self.dropped]}

    def load_state_dict(self, state: dict) -> None:
        self.entries = [(track_from_dict(t), float(r), int(n)) for t, r, n in state["entries"]]
        self.offered, self.kept, self.replayed, self.dropped = (int(c) for c in state["counts"])
