"""The evaluation set: the nine human-designed tracks and 31 unseen spline tracks.

The spline tracks come from STREAM_TEST (see generate.py), which training never draws from,
and no two tracks of the set lie within `tolerance` of each other. Training asks
`TestSet.contains` to keep a test track out of its task set (`make_generator(exclude=...)`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from agileflight.config import ConfigError, load_yaml
from agileflight.tracks.generate import STREAM_TEST, TrackGenerator, load_generator_config
from agileflight.tracks.io import load_track, save_track
from agileflight.tracks.library import library_names, load_library_track
from agileflight.tracks.track import Track

NUM_SPLINE = 31
TOLERANCE = 0.5  # [m] tracks whose gates all lie this close (in order) are the same track
INDEX = "testset.yaml"


def track_distance(a: Track, b: Track) -> float:
    """Largest gate offset between a and b under the best alignment of their gate loops
    (any starting gate, either direction); inf when the gate counts differ."""
    if a.num_gates != b.num_gates:
        return float("inf")
    g = a.num_gates
    idx = np.arange(g)
    shifts = np.concatenate([(idx[None, :] + idx[:, None]) % g, (idx[:, None] - idx[None, :]) % g])
    d = np.linalg.norm(a.positions[None, :, :] - b.positions[shifts], axis=-1)  # [2G, G]
    return float(d.max(axis=1).min())


@dataclass
class TestSet:
    tracks: list[Track]
    seed: int | None = None
    tolerance: float = TOLERANCE
    _by_count: dict = field(default_factory=dict, init=False, repr=False)

    __test__ = False  # not a pytest test class

    def __post_init__(self) -> None:
        for t in self.tracks:
            self._by_count.setdefault(t.num_gates, []).append(t)

    def __len__(self) -> int:
        return len(self.tracks)

    def __iter__(self):
        return iter(self.tracks)

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.tracks]

    def nearest(self, track: Track) -> tuple[float, Track | None]:
        best = (float("inf"), None)
        for t in self._by_count.get(track.num_gates, []):
            d = track_distance(track, t)
            if d < best[0]:
                best = (d, t)
        return best

    def contains(self, track: Track, tolerance: float | None = None) -> bool:
        """True when a test track has every gate within `tolerance` of this track's."""
        tol = self.tolerance if tolerance is None else tolerance
        return self.nearest(track)[0] <= tol


def build_testset(seed: int = 0, cfg_path: str | Path | None = None, num_spline: int = NUM_SPLINE,
                  tolerance: float = TOLERANCE) -> list[Track]:
    """Library tracks (sorted by name) then `num_spline` spline tracks from the test stream."""
    human = [load_library_track(n) for n in library_names()]
    gen = TrackGenerator("spline", load_generator_config("spline", cfg_path), STREAM_TEST,
                         prefix="test-spline", salt=(int(seed),))
    chosen = TestSet(list(human), seed, tolerance)
    spline: list[Track] = []
    index = 0
    while len(spline) < num_spline:
        track = gen(index)
        index += 1
        if chosen.contains(track):  # a near-copy of a test track: draw the next one
            continue
        track.name = f"test-spline-{len(spline):02d}"
        track.source = f"spline generator, test stream, test-set seed {seed}, draw {index - 1}"
        spline.append(track)
        chosen = TestSet(human + spline, seed, tolerance)
    return human + spline


def write_testset(seed: int, out_dir: str | Path, cfg_path: str | Path | None = None) -> TestSet:
    out = Path(out_dir)
    tracks = build_testset(seed, cfg_path)
    for t in tracks:
        save_track(t, out / f"{t.name}.yaml", header=f"agileflight test set (seed {seed}): {t.source}")
    index = {"seed": int(seed), "tolerance": TOLERANCE, "tracks": [t.name for t in tracks],
             "human": library_names(), "num_spline": NUM_SPLINE}
    (out / INDEX).write_text("# agileflight test set: `agileflight tracks testset --seed "
                             f"{seed}`\n" + yaml.safe_dump(index, sort_keys=False))
    return TestSet(tracks, seed)


def load_testset(directory: str | Path) -> TestSet:
    d = Path(directory)
    index_path = d / INDEX
    if not index_path.is_file():
        raise ConfigError(f"{index_path}: no such file (write one with `agileflight tracks testset`)")
    index = load_yaml(index_path)
    names = index.get("tracks")
    if not isinstance(names, list) or not names:
        raise ConfigError(f"{index_path}: tracks: expected a list of track names")
    tracks = [load_track(d / f"{n}.yaml") for n in names]
    return TestSet(tracks, index.get("seed"), float(index.get("tolerance", TOLERANCE)))
