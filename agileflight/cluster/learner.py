"""What the learner computes: batches of rollouts -> PPO updates -> weights and checkpoints.

`LearnerCore` is the learner service without the network. Rollouts come in (`offer`), each
with the worker that sent it, the policy version that acted and the learner life whose
weights it used (`learner_life`: a fresh id per learner process, so that a restarted learner
knows the samples acted by its predecessor's weights).
A sample older than `cluster.max_policy_lag` versions, or from a previous learner life, is
dropped and counted; the accepted ones wait in the batch.

When is a batch complete (`ready`)?
- every worker that is alive and has produced in this learner life has delivered a rollout
  to the batch (with max_policy_lag 0 this is the paper's Algorithm 1 over all the cluster's
  slots: one rollout of every slot with the current policy, then one update), or
- the batch holds `batch_steps` env-steps (asynchronous default: num_envs x rollout_steps), or
- the oldest rollout in it waited `batch_timeout_s` (a worker stopped delivering).

A rollout arrives as the wire's arrays (`RolloutArrays`); `offer` makes the learner's
`Rollout` of it, with the LSTM actor's state and episode starts or the CNN actor's images
(the learner has no env: the workers send what their actor acted on). The PPO is built as
the trainer's (`make_ppo`), so that a checkpoint's actor is the same in both; a rollout that
does not carry what this actor needs is refused (MessageError "actor") before the batch.
Then `update()` joins the batch (Rollout.cat), runs PPO.update, and writes one metrics line.

`step()` is one turn of the service's loop once the rollouts that arrived are offered: when
the batch is complete it says what the update takes (taken/1, with max_policy_lag > 0),
updates, publishes the new weights and checkpoints when due, in that order; when training
has just finished it writes the final checkpoint and publishes the weights marked done. The
service gives it the two ways out (`announce_taken`, `publish_weights`) and only encodes
and puts what they are given.
Checkpoints have the in-process trainer's format (`Trainer.checkpoint_payload`), so
`agileflight eval --checkpoint` reads them; a learner restarted on the same run directory
resumes from the latest one with its version, env steps, optimizer and normalizer.
"""
from __future__ import annotations

import collections
import math
import statistics
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
import yaml

from agileflight.cluster.run_config import ClusterRunConfig
from agileflight.cluster.wire import MessageError, RolloutArrays, check_version
from agileflight.config import to_dict
from agileflight.envs.racing import initial_action
from agileflight.eval.evaluate import make_ppo
from agileflight.metrics_log import MetricsLog
from agileflight.rl.checkpoint import CheckpointStore, load_checkpoint
from agileflight.rl.ppo import PPO, Rollout
from agileflight.training.rollout import EpisodeStats, training_score
from agileflight.training.rundir import run_checkpoint
from agileflight.training.validate import ValidationSchedule


def rollout_of(a: RolloutArrays) -> Rollout:
    """The learner's Rollout of one from the wire; the tensors share the decoded arrays."""
    t = torch.from_numpy
    opt = lambda x: None if x is None else t(x)  # noqa: E731
    return Rollout(t(a.obs), t(a.actions), t(a.logp), t(a.rewards), t(a.terminated), t(a.truncated),
                   t(a.last_obs), t(a.trunc_t), t(a.trunc_n), t(a.trunc_obs), a.version,
                   hidden=None if a.hidden_h is None else (t(a.hidden_h), t(a.hidden_c)),
                   starts=opt(a.starts), images=opt(a.images))


def check_fits(ppo: PPO, a: RolloutArrays) -> None:
    """A rollout carries exactly what `ppo`'s actor needs: an LSTM's state (h, c) [N, H] and
    episode starts [T, N], a CNN's images [T, N, H, W] uint8; an MLP's neither. MessageError
    ("actor" when a field is missing or extra, "shape"/"dtype" when it is wrong) otherwise."""
    T, N = a.obs.shape[:2]
    recurrent = a.hidden_h is not None or a.hidden_c is not None or a.starts is not None
    if ppo.recurrent:
        if a.hidden_h is None or a.hidden_c is None or a.starts is None:
            raise MessageError("actor", "rollout without hidden_h/hidden_c/starts: the learner's actor is an LSTM")
        H = ppo.actor.hidden
        for k, x, shape, dtype in (("hidden_h", a.hidden_h, (N, H), np.float32),
                                   ("hidden_c", a.hidden_c, (N, H), np.float32),
                                   ("starts", a.starts, (T, N), np.bool_)):
            if x.shape != shape:
                raise MessageError("shape", f"{k}: shape {list(x.shape)}, expected {list(shape)}")
            if x.dtype != dtype:
                raise MessageError("dtype", f"{k}: dtype {x.dtype}, expected {np.dtype(dtype)}")
    elif recurrent:
        raise MessageError("actor", "rollout with hidden_h/hidden_c/starts: the learner's actor is not recurrent")
    if ppo.vision:
        if a.images is None:
            raise MessageError("actor", "rollout without images: the learner's actor is a CNN")
        if a.images.dtype != np.uint8:
            raise MessageError("dtype", f"images: dtype {a.images.dtype}, expected uint8")
        shape = (T, N, *ppo.actor.image_shape)
        if a.images.shape != shape:
            raise MessageError("shape", f"images: shape {list(a.images.shape)}, expected {list(shape)}")
    elif a.images is not None:
        raise MessageError("actor", "rollout with images: the learner's actor is not a CNN")


@dataclass
class _Item:
    rollout: Rollout
    worker: str
    received: float
    lag: int


@dataclass
class StepResult:
    """What one `LearnerCore.step` did."""

    record: dict | None = None  # the update's metrics line; None: the batch was not complete
    checkpoint: Path | None = None  # the checkpoint it wrote after the update (None: none was due)
    finished_now: bool = False  # training reached total_env_steps: final checkpoint written, done weights published


class LearnerCore:
    def __init__(self, cfg: ClusterRunConfig, run_dir: str | Path, resume: bool = True, log=print) -> None:
        self.cfg = cfg
        self.cluster_cfg = cfg.cluster
        self.log = log
        torch.manual_seed(cfg.seed)
        self.dir = Path(run_dir)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.store = CheckpointStore(self.dir / "checkpoints", keep=cfg.keep_checkpoints)
        # as the trainer: a CNN actor gets the camera's image shape and its state size
        self.ppo = make_ppo(cfg.ppo, cfg.env, cfg.device, initial_action(cfg.env))
        self.learner_life = uuid.uuid4().hex[:12]  # this process's id: rollouts acted by another's weights are dropped
        self.env_steps = 0
        self.iteration = 0
        self.wall_before = 0.0
        self.best_metric = -math.inf
        self._best_pending = False
        # validation flights every `validation.every` updates, best_val.pt (as the trainer)
        self.validation = ValidationSchedule(cfg.validation, self.store, log=log)
        self.resumed_from: str | None = None
        latest = self.store.path("latest")
        if resume and latest.exists():
            ckpt = load_checkpoint(latest)
            self.ppo.load_state_dict(ckpt["ppo"])
            self.env_steps = int(ckpt["env_steps"])
            self.iteration = int(ckpt["iteration"])
            self.wall_before = float(ckpt.get("wall_s", 0.0))
            bm = ckpt.get("best_metric")
            self.best_metric = -math.inf if bm is None else float(bm)
            self.validation.best = float(ckpt.get("best_val", -math.inf))
            if ckpt.get("torch_rng") is not None:
                torch.set_rng_state(ckpt["torch_rng"])
            self.resumed_from = str(latest)
        (self.dir / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
        self._t0 = time.time()
        self.metrics = MetricsLog(self.dir, tensorboard=cfg.tensorboard)  # metrics.jsonl (+ TensorBoard)
        self.metrics_path = self.metrics.path

        # the batch being gathered
        self.batch: list[_Item] = []
        self._batch_eps: list[dict] = []  # finished episodes of the batch's rollouts
        self.live: set[str] = set()  # workers whose liveliness token is up
        self.producers: set[str] = set()  # workers that delivered in this life
        # counters
        self.lag_hist: collections.Counter = collections.Counter()
        self.dropped: collections.Counter = collections.Counter()  # stale, other_life, done
        self.rollouts_in = 0
        self.window = EpisodeStats()  # episodes since the last metric window (for "best")
        self._window_t = time.time()
        self.last_update: dict = {}
        self.last_episodes: dict = {}
        self.last_checkpoint: dict | None = None
        self._rate = collections.deque(maxlen=20)  # (time, env_steps) after each update
        self._rate.append((time.time(), self.env_steps))
        self.latency = collections.deque(maxlen=200)  # publish -> receive [s]
        self.sizes = collections.deque(maxlen=200)  # bytes per rollout
        self.per_worker: dict[str, dict] = {}
        self.time = collections.Counter()  # seconds: update, decode, publish, checkpoint
        self._finish_announced = self.finished  # a run resumed finished has nothing more to announce

    # ------------------------------------------------------------------ state
    @property
    def version(self) -> int:
        return self.ppo.version

    @property
    def finished(self) -> bool:
        return self.env_steps >= self.cfg.total_env_steps

    def policy_state(self) -> dict:
        return self.ppo.policy_state()

    def checkpoint_payload(self) -> dict:
        return run_checkpoint("agileflight-cluster", self.ppo, self.cfg, self.env_steps, self.iteration,
                              self.wall_before + (time.time() - self._t0), torch_rng=torch.get_rng_state(),
                              best_metric=None if self.best_metric == -math.inf else self.best_metric,
                              best_val=self.validation.best)

    def save(self) -> Path:
        t0 = time.perf_counter()
        best = self._best_pending
        self._best_pending = False
        path = self.store.save(self.checkpoint_payload(), self.version, metric=self.best_metric if best else None)
        self.last_checkpoint = {"version": self.version, "path": str(path), "time": time.time(),
                                "env_steps": self.env_steps, "best_version": self.store.index.get("best"),
                                "best_metric": self.store.index.get("best_metric")}
        self.time["checkpoint"] += time.perf_counter() - t0
        return path

    def checkpoint_path(self, which: str | int) -> Path:
        return self.store.path(which)

    # ------------------------------------------------------------------ workers
    def set_live(self, workers) -> None:
        self.live = set(workers)

    def worker_joined(self, worker: str) -> None:
        self.live.add(worker)

    def worker_left(self, worker: str) -> None:
        self.live.discard(worker)
        self.producers.discard(worker)

    # ------------------------------------------------------------------ intake
    def offer(self, msg) -> str:
        """Take a decoded rollout (wire.RolloutMessage): 'accepted', or why it was dropped
        ('stale': older than max_policy_lag, 'other_life': acted by the weights of another
        learner life, 'done': training is finished). A version from the future, or a rollout
        whose fields do not fit this learner's actor (`check_fits`), raises MessageError; the
        latter before anything is counted."""
        check_fits(self.ppo, msg.rollout)
        now = time.time()
        self.rollouts_in += 1
        seen = self.per_worker.setdefault(msg.worker, {"rollouts": 0, "accepted": 0, "last_seen": now, "timing": {}})
        seen["rollouts"] += 1
        seen["last_seen"] = now
        seen["seq"] = max(seen.get("seq", -1), int(msg.seq))
        seen["timing"] = dict(msg.timing)
        seen["slots"] = int(msg.rollout.obs.shape[1])
        self.latency.append(max(0.0, now - msg.sent_at))
        self.sizes.append(msg.size)
        if self.finished:
            self.dropped["done"] += 1
            return "done"
        if msg.learner_life != self.learner_life:
            self._producing(msg.worker)
            self.dropped["other_life"] += 1
            return "other_life"
        lag = check_version(msg.version, self.version)
        self._producing(msg.worker)
        if lag > self.cluster_cfg.max_policy_lag:
            self.dropped["stale"] += 1
            return "stale"
        self.batch.append(_Item(rollout_of(msg.rollout), msg.worker, now, lag))
        seen["accepted"] += 1
        self.window.add_arrays(msg.episodes)
        self._batch_eps.append(msg.episodes)
        return "accepted"

    def _producing(self, worker: str) -> None:
        """A live worker that delivers (even late) is waited for by the next batches; one
        without a liveliness token never is."""
        if worker in self.live:
            self.producers.add(worker)

    def taken_seqs(self) -> dict[str, int]:
        """{live worker: seq of its last rollout seen}: what an update starting now has taken (in
        its batch or dropped). Put as taken/1 before the update, so that workers collect while it runs."""
        return {worker: seen["seq"] for worker, seen in self.per_worker.items()
                if worker in self.live and "seq" in seen}

    @property
    def batch_steps(self) -> int:
        return sum(i.rollout.num_steps for i in self.batch)

    def target_steps(self) -> int:
        if self.cluster_cfg.batch_steps:
            return self.cluster_cfg.batch_steps
        return 0 if self.cluster_cfg.max_policy_lag == 0 else self.cfg.num_envs * self.cfg.rollout_steps

    def ready(self, now: float | None = None) -> bool:
        if not self.batch or self.finished:
            return False
        now = time.time() if now is None else now
        target = self.target_steps()
        if target and self.batch_steps >= target:
            return True
        waiting_for = (self.producers & self.live) - {i.worker for i in self.batch}
        if not waiting_for:
            return True
        return now - self.batch[0].received >= self.cluster_cfg.batch_timeout_s

    # ------------------------------------------------------------------ update
    def update(self) -> dict:
        """One PPO update on the batch; returns the metrics line (also written to metrics.jsonl)."""
        t0 = time.perf_counter()
        items, self.batch = self.batch, []
        eps, self._batch_eps = self._batch_eps, []
        # all of one length: the service's wire limits (steps=cfg.rollout_steps) reject any other
        rollout = Rollout.cat([i.rollout for i in items])
        n = rollout.num_steps
        lags = [i.lag for i in items]
        for lag in lags:
            self.lag_hist[lag] += 1
        self.env_steps += n
        self.ppo.set_progress(min(1.0, self.env_steps / self.cfg.total_env_steps))
        update_stats = self.ppo.update(rollout)
        self.iteration += 1
        dt = time.perf_counter() - t0
        self.time["update"] += dt

        now = time.time()
        prev_t = self._rate[-1][0]
        self._rate.append((now, self.env_steps))
        ep = EpisodeStats()
        for e in eps:
            ep.add_arrays(e)
        self.last_episodes = ep.summary()
        record = {"iteration": self.iteration, "version": self.version, "learner_life": self.learner_life,
                  "env_steps": self.env_steps,
                  "time": now, "wall_s": round(self.wall_before + now - self._t0, 3),
                  "env_steps_per_s": n / max(now - prev_t, 1e-9), "batch_steps": n, "rollouts": len(items),
                  "workers": len({i.worker for i in items}), "lag_mean": float(np.mean(lags)), "lag_max": max(lags),
                  "update_s": dt, **self.last_episodes, **update_stats}
        self.last_update = record
        self.metrics.write({k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                            for k, v in record.items()})
        # the trainer's "best": a window of log_every_s of episodes
        if now - self._window_t >= self.cfg.log_every_s or self.finished:
            summary = self.window.summary()
            metric = training_score(summary)
            if metric is not None and metric > self.best_metric:
                self.best_metric = metric
                self._best_pending = True
            self.window.clear()
            self._window_t = now
        return record

    def should_checkpoint(self) -> bool:
        return self.iteration % self.cfg.checkpoint_every == 0 or self.finished

    # ------------------------------------------------------------------ one turn of the loop
    def step(self, announce_taken: Callable[[int, dict[str, int]], None],
             publish_weights: Callable[[], None]) -> StepResult:
        """One turn of the learner's loop, after the rollouts that arrived were offered. When
        the batch is complete (`ready`), in this order: with max_policy_lag > 0,
        `announce_taken(version of the update that starts, taken_seqs())` (so that the workers
        collect while it runs); the update; `publish_weights()` (the new version's); the
        validation flights when due (`validation.every` updates; best_val.pt); a checkpoint
        when one is due. Then, once, when training has just finished: a final
        checkpoint and `publish_weights()` again (now marked done: the workers stop)."""
        result = StepResult()
        if self.ready():
            if self.cluster_cfg.max_policy_lag > 0:
                announce_taken(self.version + 1, self.taken_seqs())
            result.record = self.update()
            t0 = time.perf_counter()
            publish_weights()
            self.time["publish"] += time.perf_counter() - t0
            if self.validation.due(self.iteration):  # blocks the loop for the validation flights
                t0 = time.perf_counter()
                self.validation.run(self.ppo, self.cfg.env, self.iteration, self.env_steps, self.metrics,
                                    self.checkpoint_payload)
                self.time["validation"] += time.perf_counter() - t0
            if self.should_checkpoint():
                result.checkpoint = self.save()
        if self.finished and not self._finish_announced:
            self._finish_announced = True
            self.save()
            publish_weights()
            result.finished_now = True
        return result

    # ------------------------------------------------------------------ status
    def env_steps_per_s(self) -> float:
        if len(self._rate) < 2:
            return 0.0
        (t0, s0), (t1, s1) = self._rate[0], self._rate[-1]
        return (s1 - s0) / max(t1 - t0, 1e-9)

    def status(self) -> dict:
        now = time.time()
        lat = sorted(self.latency)
        last = self.last_update
        return {
            "run": self.cfg.run, "learner_life": self.learner_life, "version": self.version,
            "iteration": self.iteration,
            "env_steps": self.env_steps, "total_env_steps": self.cfg.total_env_steps,
            "env_steps_per_s": self.env_steps_per_s(), "finished": self.finished,
            "max_policy_lag": self.cluster_cfg.max_policy_lag, "resumed_from": self.resumed_from,
            "uptime_s": now - self._t0, "wall_s": self.wall_before + now - self._t0,
            "losses": {k: last.get(k) for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac",
                                                "lr", "action_std", "update_s")},
            "episodes": self.last_episodes,
            "checkpoint": self.last_checkpoint,
            "lag_histogram": {str(k): v for k, v in sorted(self.lag_hist.items())},
            "dropped": dict(self.dropped),
            "rollouts_in": self.rollouts_in,
            "batch": {"rollouts": len(self.batch), "steps": self.batch_steps, "target_steps": self.target_steps(),
                      "waiting_for": sorted((self.producers & self.live) - {i.worker for i in self.batch})},
            "workers": {worker: {"rollouts": seen["rollouts"], "accepted": seen["accepted"], "slots": seen.get("slots"),
                                 "last_seen_s": now - seen["last_seen"], "timing": seen["timing"],
                                 "alive": worker in self.live}
                        for worker, seen in self.per_worker.items()},
            "live_workers": sorted(self.live),
            "latency_ms": {"median": 1e3 * statistics.median(lat) if lat else None,
                           "p90": 1e3 * lat[int(0.9 * (len(lat) - 1))] if lat else None},
            "rollout_bytes": statistics.median(self.sizes) if self.sizes else None,
            "time_s": dict(self.time),
        }
