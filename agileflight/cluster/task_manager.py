"""What the task manager computes: the training task set shared by all workers' slots.

`TaskManagerCore` is the task manager service without the network. It holds the run's
`TaskSet` (agileflight/curriculum/taskset.py: tracks, flatness rules, switching) and which
worker owns which slots:

- `hello(worker, n)`: a worker joins with n slots; it gets its own back if the task manager
  knows it, else the slots nobody owns (with their tracks, task ids and flatness filters:
  the tasks go on where the last worker left them) and, if that is not enough, new slots
  with new tracks.
- `returns(msg)`: one worker's per-slot cumulative rollout rewards go into `TaskSet.step`
  (iteration = the acting policy version); the slots that switched get new tracks, to be
  sent to that worker. A worker the task manager does not know (it lost its state, or freed
  the worker as dead) is given a fresh full assignment.
- `alive(worker)` / `gone(worker)`: liveliness. A gone worker's slots are freed (owned by
  nobody, their tasks kept) and handed to the next worker that joins. `reap()` frees the
  workers that are neither alive nor heard from for `liveliness_grace_s`. After a restart
  the restored workers are unconfirmed until their token, hello or returns arrive; a worker
  that joins meanwhile takes an unconfirmed worker's slots before new ones (a worker that
  died while the task manager was down would otherwise leave its slots owned by nobody for
  good, once reaped). One that lives after all is re-slotted by its next returns.
- The whole state (task set with its flatness filters and RNG, ownership) is JSON, written
  atomically to runs/<run>/task_manager.json at every join/leave and every
  `task_state_every_s` otherwise; a restarted task manager resumes from it.
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from agileflight.cluster.run_config import ClusterRunConfig
from agileflight.curriculum.taskset import TaskSet
from agileflight.training.config import TrainConfig
from agileflight.training.tasks import make_taskset

STATE_FILE = "task_manager.json"


def make_cluster_taskset(cfg: TrainConfig, log_path: Path | None) -> TaskSet:
    """The run's task set as `make_taskset` builds it (its track source, flatness rule and the
    seed of its switch draws), with no slot active yet: slots come as workers join."""
    base = make_taskset(dataclasses.replace(cfg, num_envs=1), None)
    # make_taskset's seeds: TaskSet.from_config draws with the switching rule's seed
    # (generated tracks), TaskSet.fixed with 0 (fixed tracks never switch)
    seed = cfg.tasks.switching.seed if cfg.tasks.generator else 0
    return TaskSet(0, base.rule_factory, base.source, rng_seed=seed, log_path=log_path, replay=base.replay.cfg)


@dataclasses.dataclass
class Push:
    """Tracks to send to a worker: all its slots (full) or the switched ones."""

    worker: str
    full: bool
    slots: list[int]
    task_ids: list[int]
    tracks: list


class TaskManagerCore:
    def __init__(self, cfg: ClusterRunConfig, run_dir: str | Path, resume: bool = True, log=print) -> None:
        self.cfg = cfg
        self.cluster_cfg = cfg.cluster
        self.log = log
        self.dir = Path(run_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.state_path = self.dir / STATE_FILE
        self.tasks = make_cluster_taskset(cfg, self.dir / "tasks.jsonl")
        self.workers: dict[str, list[int]] = {}
        self.live: set[str] = set()
        self.gone_workers: set[str] = set()
        now = time.time()
        self.last_contact: dict[str, float] = {}
        self.started = now
        self.counts = {"joins": 0, "leaves": 0, "reassigned": 0, "returns": 0, "switch_pushes": 0,
                       "from_gone": 0, "owner_mismatch": 0}
        self.last_return: dict[int, float] = {}
        self.worker_info: dict[str, dict] = {}
        self.resumed = False
        self.unconfirmed: set[str] = set()  # restored from the state file, not heard from since
        if resume and self.state_path.exists():
            state = json.loads(self.state_path.read_text())
            self.tasks.load_state_dict(state["tasks"])
            self.workers = {worker: [int(s) for s in slots] for worker, slots in state["workers"].items()}
            self.counts.update(state.get("counts", {}))
            self.last_return = {int(k): float(v) for k, v in state.get("last_return", {}).items()}
            self.last_contact = {worker: now for worker in self.workers}
            self.unconfirmed = set(self.workers)
            self.resumed = True
        self._dirty = False
        self._last_save = 0.0
        self.saves = 0

    # ------------------------------------------------------------------ membership
    def _slots_of(self, worker: str) -> Push:
        slots = self.workers[worker]
        return Push(worker, True, list(slots), [self.tasks.task_id(s) for s in slots],
                    [self.tasks.track(s) for s in slots])

    def hello(self, worker: str, n: int) -> Push:
        """A worker asks for its slots: its own if known with n slots, else n new ones."""
        now = time.time()
        self.last_contact[worker] = now
        self.gone_workers.discard(worker)
        self.unconfirmed.discard(worker)
        if worker in self.workers and len(self.workers[worker]) == n:
            self.tasks.current_tracks()  # fills any slot without a track
            return self._slots_of(worker)
        if worker in self.workers:
            self.workers.pop(worker)
        self.workers[worker] = self._take(n)
        self.counts["joins"] += 1
        self.log(f"worker {worker} joined with {n} slots: {_ranges(self.workers[worker])}")
        self.save()
        return self._slots_of(worker)

    def unowned(self) -> list[int]:
        """Active slots that no worker holds (their worker left): the next worker gets them."""
        owned = {s for slots in self.workers.values() for s in slots}
        return [s for s in self.tasks.active_slots if s not in owned]

    def _take(self, n: int) -> list[int]:
        """n slots for a joining worker: unowned ones first (lowest first), then those of
        restored workers not heard from since the restart, then new ones."""
        slots = self.unowned()[:n]
        for worker in sorted(self.unconfirmed):
            if len(slots) >= n:
                break
            self.unconfirmed.discard(worker)
            self.log(f"worker {worker} not heard from since the restart: its slots go to the next worker")
            self.gone(worker)
            slots = self.unowned()[:n]
        if len(slots) < n:
            slots += [s for s, _ in self.tasks.assign(n - len(slots))]
        self.tasks.current_tracks()
        return slots

    def alive(self, worker: str) -> None:
        self.live.add(worker)
        self.unconfirmed.discard(worker)
        self.gone_workers.discard(worker)
        self.last_contact[worker] = time.time()

    def gone(self, worker: str) -> list[int]:
        """The worker's token went: its slots are owned by nobody until the next worker
        joins (their tasks are kept). Returns them."""
        self.live.discard(worker)
        self.gone_workers.add(worker)
        slots = self.workers.pop(worker, None)
        if slots is None:
            return []
        self.counts["leaves"] += 1
        self.worker_info.pop(worker, None)
        self.log(f"worker {worker} left: slots {_ranges(slots)} freed")
        self.save()
        return slots

    def reap(self, now: float | None = None) -> list[str]:
        """Free the workers neither alive nor heard from for liveliness_grace_s."""
        now = time.time() if now is None else now
        grace = self.cluster_cfg.liveliness_grace_s
        out = [worker for worker in list(self.workers)
               if worker not in self.live and now - self.last_contact.get(worker, self.started) > grace]
        for worker in out:
            self.gone(worker)
        return out

    # ------------------------------------------------------------------ returns
    def returns(self, msg) -> list[Push]:
        """One worker's returns (wire.ReturnsMessage); returns what to send back."""
        worker = msg.worker
        now = time.time()
        self.counts["returns"] += 1
        if worker in self.gone_workers and worker not in self.live:
            self.counts["from_gone"] += 1
            return []
        self.last_contact[worker] = now
        self.unconfirmed.discard(worker)
        info = self.worker_info.setdefault(worker, {"returns": 0})
        info["returns"] += 1
        info["version"] = msg.version
        info["episodes"] = dict(msg.episodes)
        info["stats"] = dict(msg.stats)
        info["last"] = now
        slots = [int(s) for s in msg.slots]
        if worker not in self.workers:
            # unknown: we lost our state or freed it as dead while it lived -> slots again
            self.workers[worker] = self._take(len(slots))
            self.counts["reassigned"] += 1
            self.log(f"worker {worker} was not known: assigned {_ranges(self.workers[worker])}")
            self.save()
            return [self._slots_of(worker)]
        if set(slots) != set(self.workers[worker]):
            self.counts["owner_mismatch"] += 1
            if len(self.workers[worker]) != len(slots):
                self.workers.pop(worker)
                self.workers[worker] = self._take(len(slots))
                self.save()
            return [self._slots_of(worker)]
        values = {s: float(v) for s, v in zip(slots, msg.values.tolist())}
        ids = {s: int(t) for s, t in zip(slots, msg.task_ids.tolist())}
        for s, v in values.items():
            self.last_return[s] = v
        crashes = None if msg.crash_rates is None else dict(zip(slots, msg.crash_rates.tolist()))
        if crashes is None and self.tasks.replay.enabled:  # a worker that sends none: no value for replay
            crashes = {}
        switched = self.tasks.step(msg.version, values, task_ids=ids, crash_rates=crashes)
        self._dirty = True
        if not switched:
            return []
        self.counts["switch_pushes"] += 1
        s_list = sorted(switched)
        return [Push(worker, False, s_list, [self.tasks.task_id(s) for s in s_list], [switched[s] for s in s_list])]

    # ------------------------------------------------------------------ persistence
    def state_dict(self) -> dict:
        return {"version": 1, "tasks": self.tasks.state_dict(), "workers": self.workers,
                "counts": self.counts, "last_return": {str(k): v for k, v in self.last_return.items()},
                "time": time.time()}

    def save(self) -> None:
        tmp = self.state_path.with_name(f".{self.state_path.name}.tmp")
        with open(tmp, "w") as f:
            json.dump(self.state_dict(), f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.state_path)
        self._dirty = False
        self._last_save = time.time()
        self.saves += 1

    def maybe_save(self, now: float | None = None) -> bool:
        now = time.time() if now is None else now
        if self._dirty and now - self._last_save >= self.cluster_cfg.task_state_every_s:
            self.save()
            return True
        return False

    def close(self) -> None:
        self.save()
        self.tasks.close()

    # ------------------------------------------------------------------ status
    def status(self) -> dict:
        now = time.time()
        stats = self.tasks.stats()
        owner = {s: worker for worker, slots in self.workers.items() for s in slots}
        slots = []
        for slot_stats in stats["slots"]:
            s = slot_stats["slot"]
            slots.append({**slot_stats, "worker": owner.get(s), "last_return": self.last_return.get(s)})
        return {
            "run": self.cfg.run, "resumed": self.resumed, "iteration": stats["iteration"],
            "num_slots": stats["active_slots"], "unowned_slots": self.unowned(), "switches": stats["switches"],
            "tasks_seen": stats["tasks_seen"], "tracks_generated": stats["tracks_generated"],
            "stale_returns": stats["stale_returns"], "ignored_returns": stats["ignored_returns"],
            "p_switch": stats["p_switch"], "source": stats["source"], "slots": slots,
            **({"replay": stats["replay"]} if "replay" in stats else {}),
            "workers": {worker: {"slots": list(held), "alive": worker in self.live,
                                 "last_contact_s": now - self.last_contact.get(worker, self.started),
                                 **{k: v for k, v in self.worker_info.get(worker, {}).items() if k != "last"}}
                        for worker, held in self.workers.items()},
            "counts": dict(self.counts), "state_file": str(self.state_path), "saves": self.saves,
            "last_save_s": now - self._last_save if self._last_save else None,
            "mean_return": float(np.mean(list(self.last_return.values()))) if self.last_return else None,
        }


def _ranges(slots: list[int]) -> str:
    """[0, 1, 2, 5] -> '0-2,5'."""
    out, run = [], []
    for s in sorted(slots):
        if run and s == run[-1] + 1:
            run.append(s)
            continue
        if run:
            out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
        run = [s]
    if run:
        out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
    return ",".join(out)
