"""Seeded track generators for training and for the test set, from disjoint seed streams.

`make_generator("spline")(seed)` is a pure function of the seed and the config: the task
manager's background pool can call it anywhere (the object pickles) and get the same track.
Training draws from STREAM_TRAIN and the test set from STREAM_TEST, so no seed of one
stream reproduces a track of the other.
"""
from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agileflight.tracks.track import Track

if TYPE_CHECKING:
    from agileflight.tracks.testset import TestSet

STREAM_TRAIN = 0x7472_6169  # "trai"
STREAM_TEST = 0x7465_7374   # "test"
KINDS = ("spline", "uniform")


def load_generator_config(kind: str, cfg_path: str | Path | None = None, overrides: list[str] | None = None):
    if kind == "spline":
        from agileflight.tracks.spline import SplineGeneratorConfig

        return SplineGeneratorConfig.from_yaml(cfg_path, overrides)
    if kind == "uniform":
        from agileflight.tracks.uniform import UniformGeneratorConfig

        return UniformGeneratorConfig.from_yaml(cfg_path, overrides)
    raise ValueError(f"unknown generator {kind!r} (known: {', '.join(KINDS)})")


def rng_for(seed: int, stream: int, salt: tuple[int, ...] = (), retry: int = 0) -> np.random.Generator:
    """The generator of one track: SeedSequence([seed, stream, *salt, (retry)])."""
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    key = [int(seed), stream, *salt] + ([retry] if retry else [])
    return np.random.default_rng(np.random.SeedSequence(key))


class TrackGenerator:
    """seed -> Track, deterministic. `exclude`: tracks to never return (the test set)."""

    def __init__(self, kind: str, cfg, stream: int = STREAM_TRAIN, exclude: "TestSet | None" = None,
                 prefix: str | None = None, salt: tuple[int, ...] = ()):
        if kind not in KINDS:
            raise ValueError(f"unknown generator {kind!r} (known: {', '.join(KINDS)})")
        self.kind, self.cfg, self.stream, self.exclude, self.salt = kind, cfg, stream, exclude, tuple(salt)
        self.prefix = prefix if prefix is not None else kind
        self.stats: Counter = Counter()  # attempts and rejections, for benchmarks

    def __call__(self, seed: int) -> Track:
        from agileflight.tracks.spline import generate_spline_track
        from agileflight.tracks.uniform import generate_uniform_track

        gen = generate_spline_track if self.kind == "spline" else generate_uniform_track
        name = f"{self.prefix}-{int(seed):06d}" if self.stream == STREAM_TRAIN else f"{self.prefix}-{int(seed):02d}"
        for retry in range(100):
            track = gen(self.cfg, rng_for(seed, self.stream, self.salt, retry), name=name, stats=self.stats)
            if self.exclude is None or not self.exclude.contains(track):
                break
        else:  # pragma: no cover - would take a test set that covers the whole space
            raise RuntimeError(f"seed {seed}: every draw matched the excluded set")
        stream = {STREAM_TRAIN: "train", STREAM_TEST: "test"}.get(self.stream, str(self.stream))
        track.source = f"{self.kind} generator, seed {int(seed)}, {stream} stream"
        track.meta.update({"seed": int(seed), "stream": stream, **({"retry": retry} if retry else {})})
        return track


def make_generator(kind: str, cfg_path: str | Path | None = None, exclude: "TestSet | None" = None,
                   overrides: list[str] | None = None) -> TrackGenerator:
    """A training-stream generator: callable(seed: int) -> Track."""
    return TrackGenerator(kind, load_generator_config(kind, cfg_path, overrides), STREAM_TRAIN, exclude)
