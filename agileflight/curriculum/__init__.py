"""Adaptive task switching: reward-flatness rules, track sources and the training task set."""
from agileflight.curriculum.flatness import (
    FlatnessRule,
    KalmanConfig,
    KalmanFlatness,
    NeverSwitch,
    RandomConfig,
    RandomSwitch,
    SpearmanConfig,
    SpearmanFlatness,
    SwitchingConfig,
    make_rule,
    rule_factory,
    switching_config,
)
from agileflight.curriculum.pool import FixedTracks, TrackPool, excluding
from agileflight.curriculum.taskset import TaskSet

__all__ = [
    "FlatnessRule", "KalmanConfig", "KalmanFlatness", "NeverSwitch", "RandomConfig", "RandomSwitch",
    "SpearmanConfig", "SpearmanFlatness", "SwitchingConfig", "make_rule", "rule_factory",
    "switching_config", "FixedTracks", "TrackPool", "excluding", "TaskSet",
]
