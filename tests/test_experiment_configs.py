"""Every experiment config loads: a key renamed in a dataclass, or a typo in a YAML file that no
test trains, fails here and not in a user's long run."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from agileflight.training.config import load_distill_config, load_train_config

EXPERIMENTS = sorted(Path(__file__).resolve().parents[1].joinpath("configs", "experiments").glob("*.yaml"))


def is_distillation(path: Path) -> bool:
    """A config for `agileflight distill`: it or a config it extends names a teacher or DAgger's settings."""
    raw = yaml.safe_load(path.read_text()) or {}
    if "teacher" in raw or "dagger" in raw:
        return True
    return "extends" in raw and is_distillation(path.parent / raw["extends"])


def test_there_are_experiments():
    assert len(EXPERIMENTS) > 20


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.stem)
def test_experiment_config_loads(path):
    cfg = (load_distill_config if is_distillation(path) else load_train_config)(path)
    assert cfg.run == yaml.safe_load(path.read_text())["run"]
