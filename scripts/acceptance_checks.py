"""What each acceptance check of the paper's spline generator costs and what it keeps out.

    python scripts/acceptance_checks.py [--count 300] [--seed 0] [--json docs/acceptance_checks.json]

For the generator as configured (configs/tracks/generator.yaml, section spline) and then with
each check skipped in turn (`skip_checks`), draws COUNT tracks from the same seeds and reports:
- cost: attempts per accepted track and generation time per track (one core, this process);
- what the check keeps out: the share of the tracks accepted without it that fail it (tracks
  the generator would otherwise train on), and the share of those that are not even flyable
  by the looser standard the out-of-family families are held to (tracks.families.FLYABLE:
  gate spacing >= 1.9 m, frames inside the padded arena, altitude, start pose, path in bounds).
A check that rejects many otherwise-accepted tracks that are still flyable narrows the
training distribution; one whose rejects are unflyable protects it.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.tracks.families import FLYABLE, FamilyConfig  # noqa: E402
from agileflight.tracks.spline import ACCEPTANCE, SplineGeneratorConfig, generate_spline_track  # noqa: E402
from agileflight.tracks.validate import check_track  # noqa: E402


def draw(cfg: SplineGeneratorConfig, count: int, seed: int):
    stats: Counter = Counter()
    t0 = time.process_time()
    tracks = [generate_spline_track(cfg, np.random.default_rng(seed + i), f"t{i}", stats) for i in range(count)]
    return tracks, stats, (time.process_time() - t0) / count


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=300, help="tracks per configuration (default 300)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="write the rows as JSON")
    args = ap.parse_args()
    base = SplineGeneratorConfig.from_yaml()
    spline_checks, flyable = base.check_config(), FamilyConfig().check_config()
    rows = []
    _, stats, sec = draw(base, args.count, args.seed)
    rows.append({"skipped": None, "attempts_per_track": stats["attempts"] / args.count, "cpu_ms_per_track": 1e3 * sec,
                 "fail_the_check": None, "unflyable_among_those": None})
    for check in ACCEPTANCE:
        cfg = dataclasses.replace(base, skip_checks=(check,))
        tracks, stats, sec = draw(cfg, args.count, args.seed)
        failing = [t for t in tracks if not check_track(t, spline_checks, only=[check])[0].ok]
        unflyable = [t for t in failing if not all(r.ok for r in check_track(t, flyable, only=FLYABLE))]
        rows.append({"skipped": check, "attempts_per_track": stats["attempts"] / args.count,
                     "cpu_ms_per_track": 1e3 * sec, "fail_the_check": len(failing) / args.count,
                     "unflyable_among_those": len(unflyable) / len(failing) if failing else None})
    print(f"spline generator, {args.count} tracks per row, seeds {args.seed}..{args.seed + args.count - 1}")
    print(f"{'skipped check':<30}{'attempts/track':>15}{'CPU ms/track':>14}{'fail it':>9}{'unflyable of those':>20}")
    for r in rows:
        fail = "-" if r["fail_the_check"] is None else f"{r['fail_the_check']:.0%}"
        unf = "-" if r["unflyable_among_those"] is None else f"{r['unflyable_among_those']:.0%}"
        print(f"{r['skipped'] or '(none: as configured)':<30}{r['attempts_per_track']:>15.1f}"
              f"{r['cpu_ms_per_track']:>14.1f}{fail:>9}{unf:>20}")
    if args.json:
        Path(args.json).write_text(json.dumps({"count": args.count, "seed": args.seed, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
