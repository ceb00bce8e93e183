"""Success by how many gates a track makes the drone enter from their far side.

    python scripts/far_side.py --set EVAL_JSON TRACKS [--set ...] [--mix CONFIG] [--count 60] [--json OUT]

Each --set pairs an `agileflight eval` JSON with the track files it flew (a glob or folder);
the tracks are grouped by their far-side entries (`tracks.geometry.far_side_entries`: a gate
that faces away from the way to it from the gate before, so the drone arrives on its far side
and must fly round the frame) and the group's success is printed. --mix also counts, for every
generator kind of a training config's mix (with its generator overrides), the share of COUNT
tracks from the validation stream (never the test stream) with at least one such gate.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.tracks.geometry import far_side_entries  # noqa: E402

GROUPS = (("none", 0, 0), ("one", 1, 1), ("two or more", 2, 10 ** 6))


def by_far_side(sets: list[tuple[str, str]]) -> dict:
    """{group: {tracks, success}} over every (eval JSON, track files) pair, and per track."""
    from agileflight.tracks.library import resolve_tracks

    per_track = []
    for result, pattern in sets:
        runs = {t["name"]: t["success_rate"] for t in json.loads(Path(result).read_text())["tracks"]}
        for track in resolve_tracks([pattern]):
            if track.name not in runs:
                raise SystemExit(f"{result}: no result for track {track.name} of {pattern}")
            per_track.append({"set": result, "track": track.name,
                              "far_side": int(far_side_entries(track.positions, track.yaws).sum()),
                              "success": runs[track.name]})
    groups = {}
    for name, lo, hi in GROUPS:
        ok = [t["success"] for t in per_track if lo <= t["far_side"] <= hi]
        groups[name] = {"tracks": len(ok), "success": float(np.mean(ok)) if ok else None}
    return {"groups": groups, "tracks": per_track}


def mix_shares(config: str, count: int) -> dict:
    """{kind: share of `count` validation-stream tracks with a far-side entry} of a config's mix."""
    from agileflight.config import load
    from agileflight.tracks.generate import STREAM_VAL, TrackGenerator, load_generator_config, override_items
    from agileflight.training.config import TrainConfig

    tasks = load(TrainConfig, config).tasks
    overrides, shares = override_items(tasks.generator_overrides), {}
    for kind in tasks.mix:
        gen = TrackGenerator(kind, load_generator_config(kind, tasks.generator_config or None, overrides.get(kind)),
                             STREAM_VAL, prefix="far-side", salt=(0,))
        flags = [bool(far_side_entries(t.positions, t.yaws).any()) for t in (gen(i) for i in range(count))]
        shares[kind] = float(np.mean(flags))
    return shares


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--set", nargs=2, action="append", default=[], metavar=("EVAL_JSON", "TRACKS"),
                    help="an eval JSON and the track files it flew")
    ap.add_argument("--mix", help="a training config: far-side share of each generator kind of its mix")
    ap.add_argument("--count", type=int, default=60, help="tracks per kind for --mix (default 60)")
    ap.add_argument("--json", help="write the figures as JSON")
    args = ap.parse_args()
    if not args.set and not args.mix:
        ap.error("give --set EVAL_JSON TRACKS, --mix CONFIG or both")
    out = {}
    if args.set:
        out.update(by_far_side([tuple(s) for s in args.set]))
        print("| gates entered from the far side | tracks | success |\n|---|---|---|")
        for name, g in out["groups"].items():
            print(f"| {name} | {g['tracks']} | " + ("-" if g["success"] is None else f"{g['success']:.1%}") + " |")
    if args.mix:
        out["mix"] = {"config": args.mix, "count": args.count, "shares": mix_shares(args.mix, args.count)}
        print("\n| training kind | tracks with a far-side entry |\n|---|---|")
        for kind, share in out["mix"]["shares"].items():
            print(f"| {kind} | {share:.0%} |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
