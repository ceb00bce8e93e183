"""Seeded track generators for training and for the test set, from disjoint seed streams.

`make_generator("spline")(seed)` is a pure function of the seed and the config: the task
manager's background pool can call it anywhere (the object pickles) and get the same track.
Training draws from STREAM_TRAIN and the test set from STREAM_TEST, so no seed of one
stream reproduces a track of the other.
"""
from __future__ import annotations

import json

from collections import Counter
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agileflight.tracks.track import Track

if TYPE_CHECKING:
    from agileflight.tracks.testset import TestSet

STREAM_TRAIN = 0x7472_6169  # "trai"
STREAM_TEST = 0x7465_7374   # "test"
STREAM_VAL = 0x7661_6c69    # "vali": the validation set that picks checkpoints
STREAM_NAMES = {STREAM_TRAIN: "train", STREAM_TEST: "test", STREAM_VAL: "validation"}
# generator kind -> section of configs/tracks/generator.yaml. `spline` is the paper's
# informed generator, `spline_wide` the same algorithm with looser acceptance limits,
# `elements_wide` the racing elements with more tight corners and hairpins, `elements_loops`
# those with loops as well.
SECTIONS = {"spline": "spline", "spline_wide": "spline_wide", "uniform": "uniform",
            "fourier": "families", "lissajous": "families", "polygon": "families", "elements": "families",
            "elements_wide": "elements_wide", "elements_loops": "elements_loops"}
# a kind that is a family's builder with its own section
FAMILY_OF = {"elements_wide": "elements", "elements_loops": "elements"}
KINDS = tuple(SECTIONS)


def load_generator_config(kind: str, cfg_path: str | Path | None = None, overrides: list[str] | None = None):
    if kind not in SECTIONS:
        raise ValueError(f"unknown generator {kind!r} (known: {', '.join(KINDS)})")
    from agileflight.tracks.cfgfile import load_section

    section = SECTIONS[kind]
    if section.startswith("spline"):
        from agileflight.tracks.spline import SplineGeneratorConfig as cls
    elif section == "uniform":
        from agileflight.tracks.uniform import UniformGeneratorConfig as cls
    else:
        from agileflight.tracks.families import FamilyConfig as cls
    return load_section(cls, section, cfg_path, overrides)


def _build(kind: str, cfg, rng: np.random.Generator, name: str, stats: Counter) -> Track:
    if kind in ("spline", "spline_wide"):
        from agileflight.tracks.spline import generate_spline_track

        track = generate_spline_track(cfg, rng, name=name, stats=stats)
    elif kind == "uniform":
        from agileflight.tracks.uniform import generate_uniform_track

        track = generate_uniform_track(cfg, rng, name=name, stats=stats)
    else:
        from agileflight.tracks.families import generate_family_track

        track = generate_family_track(FAMILY_OF.get(kind, kind), cfg, rng, name=name, stats=stats)
    track.meta["generator"] = kind
    return track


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
        name = f"{self.prefix}-{int(seed):06d}" if self.stream == STREAM_TRAIN else f"{self.prefix}-{int(seed):02d}"
        for retry in range(100):
            track = _build(self.kind, self.cfg, rng_for(seed, self.stream, self.salt, retry), name, self.stats)
            if self.exclude is None or not self.exclude.contains(track):
                break
        else:  # pragma: no cover - would take a test set that covers the whole space
            raise RuntimeError(f"seed {seed}: every draw matched the excluded set")
        stream = STREAM_NAMES.get(self.stream, str(self.stream))
        track.source = f"{self.kind} generator, seed {int(seed)}, {stream} stream"
        track.meta.update({"seed": int(seed), "stream": stream, **({"retry": retry} if retry else {})})
        return track


class MixedGenerator:
    """seed -> Track from one of several generators, chosen by `weights` from the seed alone
    (so the choice is as deterministic as each generator)."""

    def __init__(self, weights: dict[str, float], cfg_path: str | Path | None = None, stream: int = STREAM_TRAIN,
                 exclude: "TestSet | None" = None, salt: tuple[int, ...] = (),
                 overrides: dict[str, list[str]] | None = None):
        bad = [k for k in weights if k not in KINDS]
        if bad:
            raise ValueError(f"unknown generator {bad[0]!r} in the mix (known: {', '.join(KINDS)})")
        if not weights or any(w < 0 for w in weights.values()) or sum(weights.values()) <= 0:
            raise ValueError(f"mix weights must be >= 0 and not all 0, got {weights}")
        self.kinds = sorted(weights)
        w = np.array([weights[k] for k in self.kinds], dtype=float)
        self.p = w / w.sum()
        self.salt = tuple(salt)
        self.stream = stream
        overrides = overrides or {}
        self.generators = {k: TrackGenerator(k, load_generator_config(k, cfg_path, overrides.get(k)), stream, exclude,
                                             salt=salt)
                           for k in self.kinds if weights[k] > 0}

    def kind_of(self, seed: int) -> str:
        rng = rng_for(seed, self.stream, (*self.salt, 0x6D6978))  # "mix": its own draw, apart from the track's
        return self.kinds[int(rng.choice(len(self.kinds), p=self.p))]

    def __call__(self, seed: int) -> Track:
        return self.generators[self.kind_of(seed)](seed)

    @property
    def stats(self) -> Counter:
        total: Counter = Counter()
        for g in self.generators.values():
            total.update(g.stats)
        return total


def override_items(generator_overrides: dict | None) -> dict[str, list[str]]:
    """A run's `tasks.generator_overrides` ({kind: {field: value}}) as the `key=value` items
    load_generator_config takes, per kind (JSON is YAML: lists and numbers read back)."""
    return {kind: [f"{k}={json.dumps(v)}" for k, v in fields.items()]
            for kind, fields in (generator_overrides or {}).items()}


def make_generator(kind: str, cfg_path: str | Path | None = None, exclude: "TestSet | None" = None,
                   overrides: list[str] | None = None) -> TrackGenerator:
    """A training-stream generator: callable(seed: int) -> Track."""
    return TrackGenerator(kind, load_generator_config(kind, cfg_path, overrides), STREAM_TRAIN, exclude)


def make_mixed_generator(weights: dict[str, float], cfg_path: str | Path | None = None,
                         exclude: "TestSet | None" = None,
                         overrides: dict[str, list[str]] | None = None) -> MixedGenerator:
    """A training-stream generator drawing each seed's track from one of `weights`' kinds;
    overrides: kind -> `key=value` items for that kind's section."""
    return MixedGenerator(weights, cfg_path, STREAM_TRAIN, exclude, overrides=overrides)
