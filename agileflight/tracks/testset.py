"""The evaluation sets, and the validation set that picks checkpoints.

- in-family (`--family spline`, the paper's protocol): the nine human-designed tracks and 31
  unseen spline tracks;
- out-of-family (`--family oof`): tracks the paper's spline generator never makes: the
  published layouts in configs/tracks/published/ and tracks of the families in
  families.py (racing elements, Fourier and Lissajous curves, rounded polygons), each
  flyable and each rejected by the spline generator's acceptance checks;
- validation (`build_validation_set`): a few tracks of both kinds from STREAM_VAL, for
  choosing checkpoints during training without looking at either test set.

Generated test tracks come from STREAM_TEST (see generate.py), which training never draws
from, and no two tracks of a set lie within `tolerance` of each other. Training asks
`TestSet.contains` to keep a test track out of its task set (`make_generator(exclude=...)`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from agileflight.config import ConfigError, load_yaml
from agileflight.tracks.generate import STREAM_TEST, STREAM_VAL, TrackGenerator, load_generator_config, rng_for
from agileflight.tracks.io import load_track, save_track
from agileflight.tracks.library import library_names, load_library_track
from agileflight.tracks.track import Track

NUM_SPLINE = 31
# out-of-family set: tracks per family, after the published layouts
OOF_COUNTS = {"elements": 12, "fourier": 8, "lissajous": 8, "polygon": 8}
# validation set: in-family spline tracks, then out-of-family tracks per family
VAL_SPLINE = 8
VAL_COUNTS = {"elements": 3, "fourier": 2, "lissajous": 1, "polygon": 2}
TEST_FAMILIES = ("spline", "oof")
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


def published_tracks() -> list[Track]:
    """The published layouts (configs/tracks/published/*.yaml), sorted by name."""
    from agileflight.config import config_path

    d = config_path("tracks", "published")
    return [load_track(p) for p in sorted(d.glob("*.yaml"))] if d.is_dir() else []


def _family_tracks(counts: dict[str, int], stream: int, seed: int, prefix: str, chosen: list[Track],
                   tolerance: float, cfg_path: str | Path | None) -> list[Track]:
    """`counts[family]` out-of-family tracks per family, none within `tolerance` of `chosen`."""
    from agileflight.tracks.families import generate_family_track

    cfg = load_generator_config("elements", cfg_path)
    spline_checks = load_generator_config("spline", cfg_path).check_config()
    out: list[Track] = []
    for f_idx, (family, count) in enumerate(counts.items()):
        draw = 0
        made = 0
        while made < count:
            rng = rng_for(draw, stream, (int(seed), f_idx))
            draw += 1
            track = generate_family_track(family, cfg, rng, name=f"{prefix}-{family}-{made:02d}",
                                          require_out_of=spline_checks)
            if TestSet(chosen + out, seed, tolerance).contains(track):
                continue
            stream_name = "test" if stream == STREAM_TEST else "validation"
            track.source = f"{family} family, {stream_name} stream, set seed {seed}, draw {draw - 1}"
            track.meta.update({"seed": int(seed), "draw": draw - 1, "stream": stream_name})
            out.append(track)
            made += 1
    return out


def build_oof_testset(seed: int = 0, cfg_path: str | Path | None = None, tolerance: float = TOLERANCE) -> list[Track]:
    """Published layouts (sorted by name), then OOF_COUNTS tracks of each family."""
    published = published_tracks()
    return published + _family_tracks(OOF_COUNTS, STREAM_TEST, seed, "oof", list(published), tolerance, cfg_path)


def build_validation_set(seed: int = 0, cfg_path: str | Path | None = None,
                         scale: int = 1) -> tuple[list[Track], list[Track]]:
    """(in-family, out-of-family) validation tracks from STREAM_VAL: never a test track.
    `scale` times VAL_SPLINE spline tracks and VAL_COUNTS tracks per family; a larger set
    begins with the smaller one's spline tracks."""
    if not isinstance(scale, int) or scale < 1:
        raise ValueError(f"validation set scale must be an integer >= 1, got {scale!r}")
    gen = TrackGenerator("spline", load_generator_config("spline", cfg_path), STREAM_VAL, prefix="val-spline",
                         salt=(int(seed),))
    spline = [gen(i) for i in range(VAL_SPLINE * scale)]
    counts = {family: n * scale for family, n in VAL_COUNTS.items()}
    return spline, _family_tracks(counts, STREAM_VAL, seed, "val", list(spline), TOLERANCE, cfg_path)


def write_testset(seed: int, out_dir: str | Path, cfg_path: str | Path | None = None,
                  family: str = "spline") -> TestSet:
    """Write a test set (`family` spline: in-family; oof: out-of-family) and its index."""
    if family not in TEST_FAMILIES:
        raise ConfigError(f"--family: unknown {family!r} (known: {', '.join(TEST_FAMILIES)})")
    out = Path(out_dir)
    tracks = build_testset(seed, cfg_path) if family == "spline" else build_oof_testset(seed, cfg_path)
    for t in tracks:
        save_track(t, out / f"{t.name}.yaml", header=f"agileflight {family} test set (seed {seed}): {t.source}")
    index = {"seed": int(seed), "family": family, "tolerance": TOLERANCE, "tracks": [t.name for t in tracks]}
    if family == "spline":
        index.update({"human": library_names(), "num_spline": NUM_SPLINE})
    else:
        index.update({"published": [t.name for t in published_tracks()], "families": dict(OOF_COUNTS)})
    (out / INDEX).write_text(f"# agileflight test set: `agileflight tracks testset --family {family} --seed "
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
