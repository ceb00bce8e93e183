"""The config of a cluster run: a train config plus its `cluster:` section.

`ClusterRunConfig` is a `TrainConfig` (every field of the in-process trainer's config, at the
top level of the same YAML) with `cluster: ClusterConfig` (agileflight/cluster/config.py:
where the processes meet, how slots are split, the policy lag, the services' timings). The
learner, the workers, the task manager, `make up` (services/launch.py), `agileflight bench
cluster` and the wire's `config/1` use it, and the learner writes it to runs/<run>/config.yaml
(where `agileflight status` and `pull` find the router of the run `make up` started).
`agileflight train` reads the same file as a `TrainConfig` (`load_train_config`), which
ignores the `cluster:` section, so that one YAML serves both.

This module imports the training configs (and with them torch); `agileflight.cluster.config`
does not, so that services can take `DEFAULT_ROUTER` from it before they set up OpenMP.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from agileflight.cluster.config import ClusterConfig
from agileflight.config import load, require
from agileflight.training.config import TrainConfig


@dataclass
class ClusterRunConfig(TrainConfig):
    """A training run spread over processes: the trainer's config and the `cluster:` section."""

    cluster: ClusterConfig = field(default_factory=ClusterConfig)  # every field has a default

    def __post_init__(self) -> None:
        super().__post_init__()
        # the task manager hands out slots of a switching task set as workers come and go; EaP
        # moves every environment's gates together and a sequence changes the track for all
        require(self.tasks.eap is None and not self.tasks.sequence, "tasks",
                "the cluster trains fixed or generated tracks; EaP (tasks.eap) and a track sequence "
                "(tasks.sequence) train in one process: agileflight train CONFIG")


def load_cluster_run_config(path: str | Path, overrides: list[str] | None = None) -> ClusterRunConfig:
    """The ClusterRunConfig of a YAML file (with `extends` and `key=value` overrides), read
    strictly: unknown keys and bad values, in the `cluster:` section too, are errors that name
    the file and the field."""
    return load(ClusterRunConfig, path, overrides)
