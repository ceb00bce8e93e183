"""One YAML, two readings: `agileflight train` reads a TrainConfig and ignores the `cluster:`
section; the cluster reads a ClusterRunConfig (the TrainConfig plus that section), strictly
(agileflight/training/config.py, agileflight/cluster/run_config.py)."""
from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import pytest

from agileflight.cluster.config import ClusterConfig
from agileflight.cluster.run_config import ClusterRunConfig, load_cluster_run_config
from agileflight.config import ConfigError, from_dict, to_dict
from agileflight.training.config import TrainConfig, load_train_config

from procs import CLUSTER_CONFIG, ROOT


def test_the_train_config_has_no_cluster_section():
    assert "cluster" not in {f.name for f in dataclasses.fields(TrainConfig)}
    assert "cluster" not in to_dict(TrainConfig())
    with pytest.raises(ConfigError, match="cluster: unknown key for TrainConfig"):
        from_dict(TrainConfig, {"cluster": {}})  # only the loader ignores it


def test_one_yaml_serves_the_trainer_and_the_cluster():
    train = load_train_config(CLUSTER_CONFIG)
    run = load_cluster_run_config(CLUSTER_CONFIG)
    assert type(train) is TrainConfig and not hasattr(train, "cluster")
    assert isinstance(run, ClusterRunConfig) and isinstance(run, TrainConfig)
    # the cluster_tiny.yaml section, read
    assert (run.cluster.workers, run.cluster.lease_ms, run.cluster.max_message_mb) == (2, 1000, 2.0)
    # everything else is the same config
    as_train = {k: v for k, v in to_dict(run).items() if k != "cluster"}
    assert as_train == to_dict(train) and from_dict(TrainConfig, as_train) == train
    # and the cluster's config goes through its plain form (config.yaml, config/1) unchanged
    assert from_dict(ClusterRunConfig, to_dict(run)) == run


def test_the_trainer_ignores_the_cluster_section_and_its_overrides(tmp_path):
    bad = tmp_path / "bad_cluster.yaml"
    bad.write_text(f"extends: {CLUSTER_CONFIG}\ncluster: {{no_such_key: 1, lease_ms: oops}}\n")
    assert load_train_config(bad, ["cluster.max_policy_lag=3"]).num_envs == 8
    assert load_train_config(CLUSTER_CONFIG, ["cluster.no_such_key=1"]).num_envs == 8
    # the rest is still read strictly, naming the file
    with pytest.raises(ConfigError, match="bad_cluster.yaml: no_such_top_key: unknown key for TrainConfig"):
        load_train_config(bad, ["no_such_top_key=1"])


@pytest.mark.parametrize("overrides, message", [
    (["cluster.no_such_key=1"], "cluster.no_such_key: unknown key for ClusterConfig"),
    (["cluster.lease_ms=oops"], "cluster.lease_ms: expected an integer"),
    (["cluster.lease_ms=10"], "cluster.lease_ms: must be >= 500"),
    (["cluster.router=nowhere"], "cluster.router: expected a Zenoh endpoint"),
    (["no_such_top_key=1"], "no_such_top_key: unknown key for ClusterRunConfig"),
])
def test_the_cluster_reads_its_section_strictly(overrides, message):
    with pytest.raises(ConfigError, match=f"cluster_tiny.yaml: .*{message}"):
        load_cluster_run_config(CLUSTER_CONFIG, overrides)


def test_the_cluster_reads_a_yaml_without_the_section_with_its_defaults(tmp_path):
    plain = tmp_path / "plain.yaml"
    plain.write_text("run: plain\nnum_envs: 4\n")
    cfg = load_cluster_run_config(plain, ["cluster.max_policy_lag=1"])
    assert cfg.num_envs == 4 and cfg.cluster == dataclasses.replace(ClusterConfig(), max_policy_lag=1)


def test_the_cluster_section_module_loads_without_torch():
    """services/ import DEFAULT_ROUTER at import, before they set OpenMP's environment
    (passive_openmp, limit_threads): agileflight.cluster.config must not bring torch in."""
    code = ("import sys, agileflight.cluster.config as c\n"
            "assert c.DEFAULT_ROUTER and c.ClusterConfig().router == c.DEFAULT_ROUTER\n"
            "bad = sorted(m for m in sys.modules\n"
            "             if m.split('.')[0] == 'torch' or m.startswith('agileflight.training'))\n"
            "assert not bad, bad[:5]\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("experiment", ["eap", "forgetting"])
def test_the_cluster_refuses_task_sets_that_train_in_one_process_only(experiment):
    path = ROOT / "configs" / "experiments" / f"{experiment}.yaml"
    load_train_config(path)  # the trainer takes them
    with pytest.raises(ConfigError, match=r"tasks: the cluster trains fixed or generated tracks.*agileflight train"):
        load_cluster_run_config(path)
