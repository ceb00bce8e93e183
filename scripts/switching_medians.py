"""How long a track stays before its slot switches, on synthetic reward curves.

    python scripts/switching_medians.py [--tracks 30] [--seed 0] [--max-iterations 5000]

Each track's cumulative rollout reward per iteration is R_i = A (1 - exp(-i / tau)) + N(0, 1):
flat (A = 0) or saturating after a ramp of time constant tau. Every iteration the slot's
flatness rule (the defaults of agileflight/curriculum/flatness.py) answers p_switch and one
Bernoulli draw decides, as the task set does. Prints the median iteration of the switch per
rule and curve (the figures quoted in docs/switching.md).
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.curriculum.flatness import SwitchingConfig, make_rule  # noqa: E402

CURVES = [(0.0, None), (10.0, 200.0), (20.0, 500.0), (30.0, 1000.0)]  # (A, tau); A = 0: flat


def time_on_track(rule_name: str, amplitude: float, tau: float | None, rng: np.random.Generator,
                  max_iterations: int) -> int:
    rule = make_rule(SwitchingConfig(rule=rule_name))
    for i in range(1, max_iterations + 1):
        mean = amplitude * (1.0 - np.exp(-i / tau)) if tau else 0.0
        if rng.random() < rule.update(mean + rng.normal()):
            return i
    return max_iterations


def medians(tracks: int, seed: int, max_iterations: int) -> dict[str, list[float]]:
    out = {}
    for rule_name in ("kalman", "spearman"):
        rng = np.random.default_rng(seed)
        out[rule_name] = [statistics.median(time_on_track(rule_name, a, tau, rng, max_iterations)
                                            for _ in range(tracks)) for a, tau in CURVES]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", type=int, default=30, help="tracks per curve (default 30)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-iterations", type=int, default=5000, help="a track that never switches counts as this")
    args = ap.parse_args()
    result = medians(args.tracks, args.seed, args.max_iterations)
    names = ["A = 0"] + [f"tau = {tau:.0f}, A = {a:.0f}" for a, tau in CURVES[1:]]
    print(f"median iterations on a track, {args.tracks} tracks per curve, seed {args.seed}")
    print(f"{'rule':<10}" + "".join(f"{n:>20}" for n in names))
    for rule_name, row in result.items():
        print(f"{rule_name:<10}" + "".join(f"{v:>20.0f}" for v in row))


if __name__ == "__main__":
    main()
