"""How a long run's checkpoints are picked: the development set against the run's own validation.

One figure, two panels over env-steps: out-of-family success on the development set (one
`agileflight eval --json` per snapshot) beside the run's own small out-of-family validation
(metrics.jsonl `val_oof_success`); and the same for S_pw (`val_oof_s_pw`, `val_in_s_pw`). A
dashed line marks the snapshot with the highest development success, a solid one the
committed model (`--pick`, its env-steps in millions) where that is another.

    python scripts/selection_curve.py --metrics models/generalist_state/metrics.jsonl \
        --evals 'docs/ablation_body_broad_plus/eval_step_*M_dev7.json' --pick 500 --out models/generalist_state/selection.png
"""
from __future__ import annotations

import argparse
import glob
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agileflight.viz.curves import read_metrics  # noqa: E402


def development_points(pattern: str) -> list[tuple[int, float, float]]:
    """[(env_steps, success, s_pw)] of every eval JSON the pattern matches, by env-steps."""
    points = []
    for path in glob.glob(pattern):
        d = json.loads(Path(path).read_text())
        if "env_steps" not in d or "success_rate" not in d:
            raise SystemExit(f"{path}: not an `agileflight eval --json` file (no env_steps / success_rate)")
        points.append((int(d["env_steps"]), float(d["success_rate"]), float(d["s_pw"])))
    if not points:
        raise SystemExit(f"--evals {pattern!r}: no file matches")
    return sorted(points)


def plot(metrics: Path, pattern: str, out: Path, label: str, pick: float | None = None) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dev = development_points(pattern)
    val = [r for r in read_metrics(metrics) if "val_oof_s_pw" in r]
    val_steps = [r["env_steps"] / 1e6 for r in val]
    steps = [s / 1e6 for s, _, _ in dev]
    best = max(range(len(dev)), key=lambda i: dev[i][1])
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2))
    a.plot(steps, [100 * x for _, x, _ in dev], "o-", color="C3", label=f"development set ({label})")
    a.plot(val_steps, [100 * r["val_oof_success"] for r in val], ".-", color="C1",
           alpha=0.6, label="the run's validation, out of family")
    a.set_ylabel("out-of-family success [%]")
    b.plot(steps, [x for _, _, x in dev], "o-", color="C3", label=f"development set ({label})")
    b.plot(val_steps, [r["val_oof_s_pw"] for r in val], ".-", color="C1", alpha=0.6,
           label="validation, out of family")
    b.plot(val_steps, [r["val_in_s_pw"] for r in val], ".-", color="C0", alpha=0.6,
           label="validation, in family")
    b.set_ylabel("S_pw")
    for ax in (a, b):
        ax.axvline(steps[best], color="k", lw=0.8, ls="--")
        if pick is not None:
            ax.axvline(pick, color="k", lw=1.2)
        ax.set_xlabel("env-steps [M]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    title = f"most on the development set: {steps[best]:.0f}M env-steps, {100 * dev[best][1]:.1f} %"
    if pick is not None:
        near = min(range(len(dev)), key=lambda i: abs(steps[i] - pick))
        title += f"\ncommitted: {steps[near]:.0f}M, {100 * dev[near][1]:.1f} %"
    a.set_title(title, fontsize=10)
    b.set_title("S_pw")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--metrics", type=Path, required=True, help="the run's metrics.jsonl")
    p.add_argument("--evals", required=True, help="glob of the snapshots' development-set eval JSONs")
    p.add_argument("--label", default="36 out-of-family tracks, seed 7")
    p.add_argument("--pick", type=float, help="the committed model's env-steps [millions], marked")
    p.add_argument("--out", type=Path, required=True, help="the PNG to write")
    a = p.parse_args()
    if not a.metrics.is_file():
        raise SystemExit(f"--metrics {a.metrics}: no such file")
    print(plot(a.metrics, a.evals, a.out, a.label, a.pick))


if __name__ == "__main__":
    main()
