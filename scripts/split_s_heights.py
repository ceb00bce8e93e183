"""Split-S pairs in a training mix: how many tracks have one, and how low their lower gates sit,
with the generator as configured and with `stack_top_drop` widened on the element kinds
(docs/tracks.md, "Split-S dives at every height").

    python scripts/split_s_heights.py [--tracks 300] [--drop 0.0 2.0]
"""
from __future__ import annotations

import argparse

import numpy as np

from agileflight.config import config_path, load_config_data
from agileflight.tracks.generate import MixedGenerator

# the broad mix, as generalist_state_body_broad.yaml trains on it (from generalist_state_loops.yaml)
MIX = load_config_data(config_path("experiments", "generalist_state_body_broad.yaml"))["tasks"]["mix"]
ELEMENT_KINDS = ("elements", "elements_wide", "elements_loops")


def lower_gates(gen: MixedGenerator, seeds: range) -> list[list[float]]:
    """Per track, the heights of the lower gates of its split-S pairs (an upper gate, then one right under it)."""
    out = []
    for seed in seeds:
        p = gen(seed).positions
        out.append([float(p[i + 1, 2]) for i in range(len(p) - 1)
                    if np.allclose(p[i, :2], p[i + 1, :2]) and p[i, 2] > p[i + 1, 2]])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", type=int, default=300, help="training-stream seeds 0..N-1")
    ap.add_argument("--drop", type=float, nargs=2, default=(0.0, 2.0), metavar=("MIN", "MAX"))
    ap.add_argument("--below", type=float, default=2.0, help="count lower gates below this height [m]")
    args = ap.parse_args()
    wide = {k: [f"stack_top_drop=[{args.drop[0]}, {args.drop[1]}]"] for k in ELEMENT_KINDS}
    for label, overrides in (("as configured", None), (f"stack_top_drop {list(args.drop)}", wide)):
        per_track = lower_gates(MixedGenerator(MIX, overrides=overrides), range(args.tracks))
        heights = [z for t in per_track for z in t]
        low = sum(any(z < args.below for z in t) for t in per_track)
        span = f"{min(heights):.2f}-{max(heights):.2f} m" if heights else "-"
        print(f"{label}: {sum(map(bool, per_track))} of {args.tracks} tracks with a split-S, {low} with a lower "
              f"gate below {args.below} m; lower gates {span}")


if __name__ == "__main__":
    main()
