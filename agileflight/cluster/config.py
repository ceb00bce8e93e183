"""How a training run is spread over processes: the `cluster:` section of a run's YAML.

The computation is the in-process trainer's (agileflight/training/trainer.py); this section
only says where the processes meet (the router endpoint), how the slots are split over
workers, how stale a sample may be (`max_policy_lag`), and the timings and limits of the
services. Every field has a default, so any train config runs as a cluster unchanged. The
cluster's config is `ClusterRunConfig` (agileflight/cluster/run_config.py: a TrainConfig plus
this section); `agileflight train` ignores the section.

This module imports neither torch nor the training configs: services take `DEFAULT_ROUTER`
from it at import, before they set OpenMP's environment (services/common.py, passive_openmp).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass

from agileflight.config import require

_ENDPOINT = re.compile(r"^(tcp|tls|udp|quic|ws|unixsock-stream)/.+$")

# The router endpoint when nothing says otherwise: loopback, Zenoh's usual port. The one place
# it is written; services/, the commands and the tests take it from here.
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"


@dataclass
class ClusterConfig:
    # where the processes meet: routers listen here, every other process connects here
    router: str = DEFAULT_ROUTER
    # extra Zenoh settings (json5: TLS, user-password, access control); see deploy/
    zenoh_config: str = ""
    # workers `make up` starts on this machine (0: one per core)
    workers: int = 0
    # slots (drones) per worker (0: num_envs / workers, at least 1)
    envs_per_worker: int = 0
    # 0: synchronous, the paper's Algorithm 1 (every sample acted by the current policy; workers
    # wait while the learner updates). k > 0: asynchronous PPO: workers collect while the
    # learner updates and samples up to k versions old are used (decoupled clipping); more
    # env-steps/s, but fewer gains per env-step (docs/cluster.md, "Synchronous and asynchronous")
    max_policy_lag: int = 0
    # with max_policy_lag > 0: how many of a worker's rollouts may wait at the learner, not yet
    # taken into an update, when it starts the next one. 0: it waits until its last one is taken,
    # so that every update waits for the slowest worker; 1: a fast worker collects on and its
    # extra rollout goes into this update or the next (docs/cluster.md, "Scale-out, measured")
    rollouts_waiting: int = 0
    # torch threads of the learner (0: the config's `threads`, else all cores; `make up` gives
    # it the cores its workers leave free when max_policy_lag > 0, see local_learner_threads)
    learner_threads: int = 0
    # env-steps per update (0: synchronous -> one rollout from every producing worker;
    # asynchronous -> num_envs x rollout_steps)
    batch_steps: int = 0
    # the learner updates with what it holds when no batch completes for this long [s]
    batch_timeout_s: float = 60.0
    # a worker that waited this long for newer weights collects again with the ones it has [s]
    weights_timeout_s: float = 60.0
    # Zenoh link lease: a peer silent for this long is dead and its liveliness token goes [ms]
    lease_ms: int = 5000
    # messages larger than this are dropped unread [MiB]
    max_message_mb: float = 512.0
    # rollouts the learner holds undecoded (e.g. during an update) before it drops the oldest [MiB]
    rollout_queue_mb: float = 4096.0
    # the task manager writes its state at most this often (and at every join/leave) [s]
    task_state_every_s: float = 30.0
    # a restarted task manager frees the slots of workers whose token is not back after this [s]
    liveliness_grace_s: float = 5.0
    # services refresh the status they serve this often [s]
    status_every_s: float = 0.5
    # a warning about dropped messages is printed at most once per this long per reason [s]
    warn_every_s: float = 10.0

    def __post_init__(self) -> None:
        require(bool(_ENDPOINT.match(self.router)), "cluster.router",
                f"expected a Zenoh endpoint like {DEFAULT_ROUTER}, got {self.router!r}")
        require(self.workers >= 0, "cluster.workers", "must be >= 0")
        require(self.envs_per_worker >= 0, "cluster.envs_per_worker", "must be >= 0")
        require(self.max_policy_lag >= 0, "cluster.max_policy_lag", "must be >= 0")
        require(self.rollouts_waiting >= 0, "cluster.rollouts_waiting", "must be >= 0")
        require(self.learner_threads >= 0, "cluster.learner_threads", "must be >= 0")
        require(self.batch_steps >= 0, "cluster.batch_steps", "must be >= 0")
        require(self.batch_timeout_s > 0, "cluster.batch_timeout_s", "must be positive")
        require(self.weights_timeout_s > 0, "cluster.weights_timeout_s", "must be positive")
        require(self.lease_ms >= 500, "cluster.lease_ms", "must be >= 500")
        require(self.max_message_mb > 0, "cluster.max_message_mb", "must be positive")
        require(self.rollout_queue_mb > 0, "cluster.rollout_queue_mb", "must be positive")
        require(self.task_state_every_s > 0, "cluster.task_state_every_s", "must be positive")
        require(self.liveliness_grace_s >= 0, "cluster.liveliness_grace_s", "must be >= 0")
        require(self.status_every_s > 0, "cluster.status_every_s", "must be positive")
        require(self.warn_every_s >= 0, "cluster.warn_every_s", "must be >= 0")

    @property
    def max_message_bytes(self) -> int:
        return int(self.max_message_mb * 1024 * 1024)

    def num_workers(self) -> int:
        """Workers to start on this machine."""
        return self.workers or os.cpu_count() or 1

    def local_learner_threads(self, threads: int, local_workers: int) -> int:
        """Threads for a learner that shares this machine with `local_workers` workers: synchronous
        workers wait during updates, so it takes every core; asynchronous ones collect meanwhile,
        so it takes the cores they leave (at least one)."""
        if self.learner_threads or threads:
            return self.learner_threads or threads
        cores = os.cpu_count() or 1
        return cores if self.max_policy_lag == 0 else max(1, cores - local_workers)

    def slots_per_worker(self, num_envs: int, workers: int | None = None) -> int:
        """Slots of one worker: envs_per_worker, or num_envs split over the workers."""
        if self.envs_per_worker:
            return self.envs_per_worker
        return max(1, num_envs // (workers or self.num_workers()))
