"""Plot a run's training curves (metrics.jsonl) to a PNG.

    python scripts/plot_metrics.py runs/<run>/metrics.jsonl --out models/<run>/training.png
"""
from __future__ import annotations

import argparse
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("metrics")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    rows = [json.loads(line) for line in open(args.metrics) if line.strip()]
    x = [r["env_steps"] / 1e6 for r in rows]
    panels = [("ep_return", "episode return"), ("ep_gates", "gates per episode"),
              ("success_rate", "success rate (training episodes)"), ("lap_time_best", "best lap [s]"),
              ("action_std", "action std"), ("switches", "task switches")]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), dpi=110)
    for ax, (key, title) in zip(axes.flat, panels):
        ax.plot(x, [r.get(key) if r.get(key) is not None else float("nan") for r in rows], lw=1)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("env-steps [M]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(args.metrics, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
