"""A sequential curriculum: every slot flies one track for a budget of env-steps, then the next.

The paper's catastrophic-forgetting appendix trains on the four core tracks (Figure8, BigS,
Kidney, SplitS), each alone for a quarter of the budget. `SequentialTasks` is that schedule
with the interface the trainer uses of `TaskSet` (`initial_tracks`, `current_tracks`,
`step`, `stats`, `state_dict`, `load_state_dict`, `close`), so it drops in for it.

Env-steps are counted by the calls to `step()`: one per rollout of `steps_per_iteration`
(num_envs x rollout_steps), or the trainer's own count when it passes `env_steps`. The
rollout that reaches a stage's end is still flown on that stage's track; `step()` then
returns every slot with the next track, which starts with the next rollout.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from agileflight.tracks.track import Track
from agileflight.curriculum.events import append_event

__all__ = ["CORE_TRACKS", "SequentialTasks"]

CORE_TRACKS = ("figure8", "bigs", "kidney", "splits")  # the paper's core tracks, in its order


class SequentialTasks:
    """All `num_slots` slots on tracks[k] for env-steps [k S, (k + 1) S), S = steps_per_track;
    the last track stays on once its stage is over."""

    def __init__(self, tracks: Sequence[Track], steps_per_track: int, num_slots: int, steps_per_iteration: int,
                 log_path: str | Path | None = None) -> None:
        if not tracks:
            raise ValueError("a sequential curriculum needs at least one track")
        if steps_per_track < 1 or num_slots < 1 or steps_per_iteration < 1:
            raise ValueError(f"steps_per_track ({steps_per_track}), num_slots ({num_slots}) and "
                             f"steps_per_iteration ({steps_per_iteration}) must be >= 1")
        self.tracks = list(tracks)
        self.steps_per_track = int(steps_per_track)
        self.num_slots = int(num_slots)
        self.steps_per_iteration = int(steps_per_iteration)
        self.log_path = None if log_path is None else Path(log_path)
        self.env_steps = 0
        self.iteration = 0
        self.stage = 0
        self.switches = 0  # slot switches, as TaskSet counts them: num_slots per change of track
        self._logged_start = False

    @classmethod
    def from_names(cls, names: Sequence[str], steps_per_track: int, num_slots: int, steps_per_iteration: int,
                   log_path: str | Path | None = None) -> "SequentialTasks":
        """Tracks given as specs of agileflight.tracks.library (library names or files)."""
        from agileflight.tracks.library import resolve_tracks

        return cls(resolve_tracks(list(names)), steps_per_track, num_slots, steps_per_iteration, log_path)

    # -- the schedule ---------------------------------------------------------------------------
    @property
    def capacity(self) -> int:
        return self.num_slots

    @property
    def active_slots(self) -> list[int]:
        return list(range(self.num_slots))

    @property
    def current(self) -> Track:
        return self.tracks[self.stage]

    def stage_at(self, env_steps: int) -> int:
        return min(int(env_steps) // self.steps_per_track, len(self.tracks) - 1)

    @property
    def next_switch_at(self) -> int | None:
        """Env-steps at which the next track takes over (None on the last track)."""
        return None if self.stage == len(self.tracks) - 1 else (self.stage + 1) * self.steps_per_track

    def current_tracks(self) -> dict[int, Track]:
        self._log_start()
        return {i: self.current for i in range(self.num_slots)}

    def initial_tracks(self) -> list[Track]:
        return list(self.current_tracks().values())

    def step(self, iteration: int, slot_returns: np.ndarray | Mapping[int, float] | None = None,
             task_ids=None, env_steps: int | None = None, crash_rates=None) -> dict[int, Track]:
        """Count one rollout (or take the trainer's `env_steps`); {slot: track} for every slot
        when the track changes, else {}. The returns and crash_rates are not used: the
        schedule is fixed."""
        if slot_returns is not None and not isinstance(slot_returns, Mapping):
            n = len(np.asarray(slot_returns).reshape(-1))
            if n != self.num_slots:
                raise ValueError(f"slot_returns: expected {self.num_slots} values (capacity), got {n}")
        self._log_start()
        self.iteration = int(iteration)
        self.env_steps = int(env_steps) if env_steps is not None else self.env_steps + self.steps_per_iteration
        stage = self.stage_at(self.env_steps)
        if stage == self.stage:
            return {}
        old, self.stage = self.current, stage
        self.switches += self.num_slots
        self._log({"event": "sequence", "iteration": self.iteration, "env_steps": self.env_steps,
                   "stage": stage, "old": old.name, "new": self.current.name})
        return self.current_tracks()

    def stats(self) -> dict:
        return {
            "iteration": self.iteration,
            "active_slots": self.num_slots,
            "free_slots": 0,
            "switches": self.switches,
            "tasks_seen": self.stage + 1,
            "tracks_generated": 0,
            "p_switch": {"mean": None, "min": None, "max": None},  # no switching rule: a fixed schedule
            "stage": self.stage,
            "track": self.current.name,
            "env_steps": self.env_steps,
            "next_switch_at": self.next_switch_at,
            "schedule": [t.name for t in self.tracks],
        }

    # -- persistence ----------------------------------------------------------------------------
    def state_dict(self) -> dict:
        return {"version": 1, "kind": "sequential", "tracks": [t.name for t in self.tracks],
                "steps_per_track": self.steps_per_track, "env_steps": self.env_steps,
                "iteration": self.iteration, "stage": self.stage, "switches": self.switches}

    def load_state_dict(self, state: Mapping) -> None:
        """Resume where the state was taken; a state of another schedule is an error."""
        if state.get("kind") != "sequential" or state.get("version") != 1:
            raise ValueError(f"state is for a {state.get('kind', 'task set')!r} curriculum, not a sequential one (version 1)")
        mine = ([t.name for t in self.tracks], self.steps_per_track)
        theirs = (list(state["tracks"]), int(state["steps_per_track"]))
        if mine != theirs:
            raise ValueError(f"state is for the sequence {theirs[0]} with {theirs[1]} steps per track, "
                             f"this one is {mine[0]} with {mine[1]}")
        self.env_steps = int(state["env_steps"])
        self.iteration = int(state["iteration"])
        self.stage = int(state["stage"])
        self.switches = int(state["switches"])
        self._logged_start = True  # the resumed run's start was logged by the first one

    def close(self) -> None:
        pass

    # -- internals -------------------------------------------------------------------------------
    def _log_start(self) -> None:
        if not self._logged_start:
            self._logged_start = True
            self._log({"event": "sequence", "iteration": self.iteration, "env_steps": self.env_steps,
                       "stage": self.stage, "old": None, "new": self.current.name})

    def _log(self, record: dict) -> None:
        append_event(self.log_path, record)
