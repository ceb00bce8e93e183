"""How a policy flies its own training distribution: fresh tracks of every generator kind of its
run's mix (with the run's generator overrides), drawn from the training stream at seeds far
beyond any a run draws, flown as `agileflight eval` flies a test set; success and S_pw per kind.

    python scripts/own_distribution.py CHECKPOINT [--count 10] [--seed 700000] [--runs 10] [--json OUT]
        [--save-tracks DIR]

--save-tracks writes every track flown as DIR/<name>.yaml, so that one the policy fails can be
trained on alone (`agileflight train configs/experiments/st_splits.yaml 'tasks.tracks=[DIR/NAME.yaml]'
run=st_NAME`): a specialist that flies it says the track is flyable.

A policy that fails the kinds it trained on as often as the out-of-family ones has a learning
problem there, not only a distribution one. A 5e7 run draws about 4,000 tracks (task ids from
tasks.seed on); the default seeds start at 700,000.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import torch

from agileflight.eval.evaluate import evaluate, load_policy
from agileflight.eval.metrics import overall
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.tracks.generate import make_generator, override_items
from agileflight.tracks.io import save_track
from agileflight.tracks.testset import TestSet, build_oof_testset, build_testset


def kinds_of(tasks: dict) -> dict[str, float]:
    """The generator kinds a run's `tasks` section draws from, with their weights."""
    if tasks.get("tracks") or tasks.get("sequence") or tasks.get("eap"):
        raise ValueError("the run trained on named tracks, not on generated ones: it has no distribution to draw from")
    if tasks.get("generator", "spline") == "mix":
        return {k: float(w) for k, w in tasks["mix"].items() if w > 0}
    return {tasks.get("generator", "spline"): 1.0}


def own_tracks(tasks: dict, count: int, seed: int) -> dict[str, list]:
    """`count` tracks of each kind, seeds seed..seed+count-1 of the training stream, never a test track."""
    overrides = override_items(tasks.get("generator_overrides"))
    test_seed = int(tasks.get("testset_seed", 0))
    test = TestSet(build_testset(test_seed) + build_oof_testset(test_seed), test_seed)
    out = {}
    for kind in kinds_of(tasks):
        gen = make_generator(kind, tasks.get("generator_config") or None, exclude=test, overrides=overrides.get(kind))
        out[kind] = [gen(s) for s in range(seed, seed + count)]
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--count", type=int, default=10, help="tracks per kind (default: 10)")
    ap.add_argument("--seed", type=int, default=700_000, help="first training-stream seed (default: 700000)")
    ap.add_argument("--runs", type=int, default=10, help="runs per track (default: 10)")
    ap.add_argument("--steps", type=int, default=1000, help="control steps per run (default: 1000, as eval)")
    ap.add_argument("--eval-seed", type=int, default=0, help="seed of the runs' start jitter (default: 0)")
    ap.add_argument("--json", help="write the result here")
    ap.add_argument("--save-tracks", metavar="DIR", help="write every track flown as DIR/<name>.yaml")
    args = ap.parse_args()
    torch.set_num_threads(1)
    tasks = load_checkpoint(args.checkpoint, "cpu")["config"]["tasks"]
    by_kind = own_tracks(tasks, args.count, args.seed)
    policy = load_policy(args.checkpoint)
    tracks = [t for ts in by_kind.values() for t in ts]
    if args.save_tracks:
        for t in tracks:
            save_track(t, Path(args.save_tracks) / f"{t.name}.yaml",
                       header=f"training stream of {args.checkpoint}'s mix: scripts/own_distribution.py --seed {args.seed}")
        print(f"wrote {len(tracks)} tracks to {args.save_tracks}/")
    result = evaluate(policy, tracks, runs=args.runs, steps=args.steps, seed=args.eval_seed)
    kinds, start = {}, 0
    for kind, ts in by_kind.items():
        kinds[kind] = overall(result["tracks"][start:start + len(ts)])
        start += len(ts)
        print(f"{kind:>15}: success {kinds[kind]['success_rate']:6.1%}   S_pw {kinds[kind]['s_pw']:.4f}   "
              f"tracks flown {kinds[kind]['tracks_flown']}/{len(ts)}")
    print(f"{'all':>15}: success {result['success_rate']:6.1%}   S_pw {result['s_pw']:.4f}")
    if args.json:
        out = {"checkpoint": args.checkpoint, "env_steps": result["env_steps"], "seed": args.seed, "count": args.count,
               "runs": args.runs, "steps": args.steps, "eval_seed": args.eval_seed, "mix": kinds_of(tasks),
               "generator_overrides": tasks.get("generator_overrides") or {}, "kinds": kinds,
               "s_pw": result["s_pw"], "success_rate": result["success_rate"], "tracks": result["tracks"]}
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
