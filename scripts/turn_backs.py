"""How often a generator's tracks turn back between consecutive gates.

    python scripts/turn_backs.py [--count 40] [--seed 0] [--json docs/turn_backs.json]

For each generator of configs/tracks/generator.yaml, COUNT tracks from the validation stream
(never the test stream) and the share of consecutive gate pairs that are turn-backs
(`tracks.geometry.turn_backs`: the way from one gate to the next more than 90 deg off either
gate's pass direction, so the drone cannot fly straight on). The out-of-family families are
listed too: a kind the training mix rarely shows is a kind the policy has not learnt.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.tracks.generate import KINDS, STREAM_VAL, TrackGenerator, load_generator_config  # noqa: E402
from agileflight.tracks.geometry import turn_backs  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=40, help="tracks per generator (default 40)")
    ap.add_argument("--seed", type=int, default=0, help="salt of the validation stream (default 0)")
    ap.add_argument("--json", help="write the table as JSON")
    args = ap.parse_args()
    rows = {}
    print("| generator | tracks | gate pairs | turn-backs |\n|---|---|---|---|")
    for kind in KINDS:
        gen = TrackGenerator(kind, load_generator_config(kind), STREAM_VAL, prefix="turn-backs", salt=(args.seed,))
        flags = np.concatenate([turn_backs(t.positions, t.yaws) for t in (gen(i) for i in range(args.count))])
        rows[kind] = {"tracks": args.count, "pairs": int(flags.size), "turn_backs": float(flags.mean())}
        print(f"| {kind} | {args.count} | {flags.size} | {flags.mean():.1%} |", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"count": args.count, "seed": args.seed, "stream": "validation",
                                               "generators": rows}, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
