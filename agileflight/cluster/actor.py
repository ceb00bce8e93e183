"""What a worker computes: its slots of the racing task, stepped by a copy of the actor.

`ActorCore` is the body of a worker's loop without the network: it takes weights
(`load_weights`, PPO.policy_state() as the learner sends it) and tracks for its slots
(`assign`), and `collect()` returns one rollout of all its slots with the behaviour
log-probabilities and the acting policy version, each slot's cumulative rollout reward (the
task manager's input, as in the in-process trainer) and the finished episodes. The services
layer (services/worker.py) only moves these in and out of messages.

Actors: the PPO is built as the trainer's (`make_ppo`): an MLP, LSTM or CNN actor as the
config says. An LSTM actor's memory (its state (h, c) and which slots begin an episode at the
next step) is carried from one rollout to the next, as the trainer's: zero state and every
slot a start when the slots first get tracks, a start for every slot that gets a new track
(`assign`); new weights do not reset it. Its rollouts carry the state at their start and the
starts; a CNN actor's carry the images it acted on (agileflight.cluster.wire: with
84 x 84 images, 7 KiB per slot-step, a rollout of 100 steps of 128 slots is 92.7 MB (88.4 MiB),
which `cluster.max_message_mb` must allow: `rollout_bytes()` estimates it and the core refuses
to start, a ConfigError naming that setting, when it does not fit).

Slots: the task manager numbers slots across the cluster; a worker holds `num_slots` of them,
local index j <-> global slot `slots[j]`, each with the task id of its current track (echoed
with its return so that a value earned on a track that was switched meanwhile is dropped).

Weights: `take_weights` picks the newest of the weights messages that arrived and loads it
when it replaces ours (a newer version, or the first weights of a new learner life: the id
of one learner process, `learner_life`, which a restarted learner changes even when its
version is lower).

Policy lag: L = `max_policy_lag` = 0 is the synchronous loop: act one rollout with a
version, send it, wait for the update's new weights. With L > 0 a worker acts again with the
same version (at most L + 1 rollouts with one version, `may_collect`) once the learner has
taken its last rollout into an update (the learner's `taken/1` message, `note_taken`): it
collects while the learner updates, and never produces a rollout that would wait behind
another of its own and arrive too old to be used. With `cluster.rollouts_waiting` = k > 0 it
does not wait for that: it collects on while at most k of its rollouts wait at the learner,
so that an update does not wait for the slowest worker (a fast worker's extra rollout goes
into this update or the next, at most L versions old).

Waiting: `wait_decision(waited_s)` says what the worker does next: collect now, wait for
newer weights (or the learner's `taken/1`), or, after `cluster.weights_timeout_s` of waiting,
give up waiting and act again with the weights it has (`give_up_waiting`).
"""
from __future__ import annotations

import time
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from agileflight.cluster.run_config import ClusterRunConfig
from agileflight.config import ConfigError
from agileflight.envs.observation import obs_dim
from agileflight.envs.racing import RacingEnv, initial_action
from agileflight.eval.evaluate import make_ppo
from agileflight.rl.ppo import Rollout
from agileflight.tracks.track import Track
from agileflight.training.rollout import EpisodeStats, collect


def worker_seed(base: int, worker: str) -> int:
    """A worker's own seed: the run's seed mixed with its name (stable across restarts)."""
    return (int(base) * 1_000_003 + zlib.crc32(worker.encode())) % (2 ** 31)


@dataclass
class Collected:
    rollout: Rollout
    seq: int  # this worker's rollout number
    slots: np.ndarray  # [N] global slot numbers
    task_ids: np.ndarray  # [N] task each slot flew during the rollout
    returns: np.ndarray  # [N] float64 cumulative rollout reward per slot
    episodes: EpisodeStats  # the episodes that finished in it
    summary: dict  # counts over the rollout
    collect_s: float
    crash_rates: np.ndarray  # [N] float64 crashes per env-step per slot (failed-track replay ranks by it)


# What a worker does next (ActorCore.wait_decision)
COLLECT = "collect"  # collect a rollout with the weights it has
WAIT = "wait"  # wait for newer weights (or for the learner to take its last rollout)
TIMED_OUT = "timed_out"  # waited weights_timeout_s for them: act again with the weights it has


@dataclass
class WeightsChoice:
    """What `ActorCore.take_weights` did with the weights messages that arrived."""

    chosen: Any = None  # the newest of them (None: there were none)
    loaded: bool = False  # chosen replaced our weights
    new_learner: bool = False  # loaded, and from another learner life than the weights we had
    stale: bool = False  # chosen is an older version of our own learner life's: ignored


@dataclass
class ActorCore:
    cfg: ClusterRunConfig
    num_slots: int
    seed: int = 0
    device: str = "cpu"
    env: RacingEnv | None = None
    slots: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    task_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    learner_life: str = ""  # the learner life (one learner process) whose weights we act with
    has_weights: bool = False
    training_finished: bool = False  # weights marked done arrived: the run is over
    rollouts_this_version: int = 0
    ignored_slots: int = 0
    seq: int = -1  # number of the last rollout collected
    taken_up_to: int = -1  # the learner has taken our rollouts up to this number

    def __post_init__(self) -> None:
        if self.num_slots < 1:
            raise ValueError(f"a worker needs at least one slot, got {self.num_slots}")
        torch.manual_seed(self.seed)
        # as the trainer's (the initial weights are replaced by the learner's before acting)
        self.ppo = make_ppo(self.cfg.ppo, self.cfg.env, self.device, initial_action(self.cfg.env))
        self.obs: torch.Tensor | None = None
        # an LSTM actor's (state, episode-start mask [N] bool) between rollouts; set when the
        # slots first get tracks
        self.memory: tuple | None = None
        limit = self.cfg.cluster.max_message_bytes
        if self.rollout_bytes() > limit:
            raise ConfigError(
                f"cluster.max_message_mb: a rollout of this worker ({self.num_slots} slots x {self.cfg.rollout_steps} "
                f"steps{', with images' if self.ppo.vision else ''}) is about {self.rollout_bytes() / 2**20:.1f} MiB, "
                f"more than the limit of {limit / 2**20:g} MiB: raise cluster.max_message_mb, or give the worker "
                "fewer slots (--envs, cluster.envs_per_worker) or the run fewer rollout_steps")

    def rollout_bytes(self) -> int:
        """About the bytes of one rollout message of this worker (without truncations and
        finished episodes): per slot-step the observation, action, log-prob, reward and done
        flags, an LSTM's start flag, a CNN's H x W image; per slot the last observation and an
        LSTM's (h, c)."""
        T, N, D, A = self.cfg.rollout_steps, self.num_slots, obs_dim(self.cfg.env.gates_observed), RacingEnv.act_dim
        per_step = 4 * (D + A + 2) + 2
        per_slot = 4 * D + 16
        if self.ppo.recurrent:
            per_step += 1
            per_slot += 2 * 4 * self.ppo.actor.hidden
        if self.ppo.vision:
            cam = self.cfg.env.image.camera
            per_step += cam.height * cam.width
        return T * N * per_step + N * per_slot + 4096

    # ------------------------------------------------------------------ weights
    @property
    def version(self) -> int:
        return self.ppo.version

    def actor_shapes(self) -> dict[str, tuple[int, ...]]:
        """{name: shape} of the actor: what incoming weights must match."""
        return {k: tuple(v.shape) for k, v in self.ppo.actor.state_dict().items()}

    def wants(self, version: int, learner_life: str) -> bool:
        """Whether weights of (version, learner_life) replace ours: newer, or from a new learner life."""
        return not self.has_weights or learner_life != self.learner_life or version > self.ppo.version

    def load_weights(self, state: dict, learner_life: str) -> None:
        self.ppo.load_policy_state(state)
        self.learner_life = learner_life
        self.has_weights = True
        self.rollouts_this_version = 0

    def take_weights(self, offers) -> WeightsChoice:
        """Of the weights messages that arrived, in order (anything with `version`,
        `learner_life`, `done` and `state`, as wire.WeightsMessage), take the newest: the last
        one of a learner life other than the one before it, else the highest version. Marks
        the run finished when it says done, and loads it when it replaces ours (`wants`)."""
        chosen = None
        for offer in offers:
            if chosen is None or offer.learner_life != chosen.learner_life or offer.version > chosen.version:
                chosen = offer
        if chosen is None:
            return WeightsChoice()
        if chosen.done:
            self.training_finished = True
        if not self.wants(chosen.version, chosen.learner_life):
            stale = chosen.learner_life == self.learner_life and chosen.version < self.version
            return WeightsChoice(chosen, stale=stale)
        new_learner = self.has_weights and chosen.learner_life != self.learner_life
        self.load_weights(chosen.state, chosen.learner_life)
        return WeightsChoice(chosen, loaded=True, new_learner=new_learner)

    def note_taken(self, learner_life: str, seq: int) -> None:
        """The learner (life `learner_life`) took our rollouts up to `seq` into an update."""
        if learner_life == self.learner_life:
            self.taken_up_to = max(self.taken_up_to, int(seq))

    def may_collect(self) -> bool:
        """Ready, and either weights not acted with yet, or (max_policy_lag > 0) fewer than
        max_policy_lag + 1 rollouts with them and at most `cluster.rollouts_waiting` of ours
        not yet taken by the learner."""
        if not self.ready:
            return False
        if self.rollouts_this_version == 0:
            return True
        c = self.cfg.cluster
        return self.rollouts_this_version <= c.max_policy_lag and self.seq - self.taken_up_to <= c.rollouts_waiting

    # ------------------------------------------------------------------ waiting
    @property
    def weights_timeout_s(self) -> float:
        return self.cfg.cluster.weights_timeout_s

    def wait_decision(self, waited_s: float) -> str:
        """What to do next, having waited `waited_s` seconds since the worker last found it
        could not collect: COLLECT (`may_collect`), WAIT (for newer weights or the learner's
        taken/1), or TIMED_OUT (waited `cluster.weights_timeout_s`: call `give_up_waiting`, then
        collect with the weights we have). A worker without weights or tracks only waits."""
        if self.may_collect():
            return COLLECT
        if not self.ready or waited_s < self.weights_timeout_s:
            return WAIT
        return TIMED_OUT

    def wait_left_s(self, waited_s: float) -> float:
        """Seconds of waiting left before TIMED_OUT."""
        return max(0.0, self.weights_timeout_s - waited_s)

    def give_up_waiting(self) -> None:
        """No newer weights came in `cluster.weights_timeout_s`: act again with ours, as if
        they had just arrived (their rollout count starts over)."""
        self.rollouts_this_version = 0

    # ------------------------------------------------------------------ tracks
    @property
    def ready(self) -> bool:
        return self.has_weights and self.env is not None

    def assign(self, slots, task_ids, tracks: list[Track], full: bool) -> int:
        """Take tracks for slots. full: these are all our slots (first assignment, or the task
        manager reassigned us). Returns how many slots changed; slots not ours are ignored.
        A slot with a new track begins a new episode: an LSTM actor's start flag is set."""
        slots = np.asarray(slots, np.int64)
        task_ids = np.asarray(task_ids, np.int64)
        if full:
            if len(slots) != self.num_slots:
                raise ValueError(f"assignment of {len(slots)} slots for a worker of {self.num_slots}")
            self.slots, self.task_ids = slots.copy(), task_ids.copy()
            if self.env is None:
                self.env = RacingEnv(self.cfg.env, list(tracks), self.device, seed=self.seed)
                self.obs = self.env.reset()
                if self.ppo.recurrent:  # every slot was just reset: zero state, all starts
                    self.memory = (self.ppo.initial_state(self.num_slots), torch.ones(self.num_slots, dtype=torch.bool))
            else:
                self.env.set_tracks(list(range(self.num_slots)), list(tracks))
                self.obs = self.env.observation()
                if self.memory is not None:
                    self.memory[1][:] = True  # new tracks are new episodes
            return len(slots)
        if self.env is None:
            raise ValueError("a partial assignment before the first full one")
        where = {int(s): j for j, s in enumerate(self.slots)}
        local, new_tracks = [], []
        for s, tid, t in zip(slots.tolist(), task_ids.tolist(), tracks):
            j = where.get(s)
            if j is None:
                self.ignored_slots += 1
                continue
            local.append(j)
            new_tracks.append(t)
            self.task_ids[j] = tid
        if local:
            self.env.set_tracks(local, new_tracks)
            self.obs = self.env.observation()
            if self.memory is not None:
                self.memory[1][local] = True  # a new track is a new episode
        return len(local)

    # ------------------------------------------------------------------ acting
    def collect(self) -> Collected:
        """One rollout of cfg.rollout_steps from every slot with the current actor (an LSTM's
        memory carried on from the last one; a CNN's images kept in the rollout)."""
        if not self.ready:
            raise RuntimeError("collect() before weights and tracks arrived")
        t0 = time.perf_counter()
        stats = EpisodeStats()
        task_ids = self.task_ids.copy()
        rollout, self.obs, self.memory = collect(self.env, self.ppo, self.obs, self.cfg.rollout_steps, stats,
                                                 self.memory)
        returns = rollout.rewards.sum(0).to(torch.float64).numpy()
        self.rollouts_this_version += 1
        self.seq += 1
        n = len(stats.returns)
        summary = {"episodes": n, "success": float(sum(stats.success)), "crashed": float(sum(stats.crashed)),
                   "laps": float(sum(stats.laps)), "gates": float(sum(stats.gates)),
                   "return_sum": float(sum(stats.returns))}
        return Collected(rollout, self.seq, self.slots.copy(), task_ids, returns, stats, summary,
                         time.perf_counter() - t0, rollout.crash_rates())
