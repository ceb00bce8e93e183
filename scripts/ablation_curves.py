"""The ablations over training, from the runs' validation records (metrics.jsonl `val_*`).

- docs/ablations/switching_curves.png: validation S_pw over env-steps for the switching rules
  (Kalman, Spearman, random, never), in-family and out-of-family, one line per seed.
- docs/ablations/frame_curves.png: the same for the main row in the world frame and in the body frame.
- docs/ablations/forgetting.png: the forgetting run's success on each core track over
  env-steps, the track being trained at the time shaded, one line style per seed.

The records are first copied to docs/ablations/curves/<run>.json (committed), so the figures
can be redrawn without the runs; a run folder present under --runs-dir refreshes its JSON.

    python scripts/ablation_curves.py [--runs-dir runs]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agileflight.viz.curves import read_metrics  # noqa: E402

OUT = ROOT / "docs" / "ablations"
CURVES = OUT / "curves"
SWITCHING = (("generalist_state_paper", "Kalman"), ("generalist_state_spearman", "Spearman"),
             ("generalist_state_random_switch", "random"), ("generalist_state_no_switch", "never"))
FRAMES = (("generalist_state_paper", "world frame (the paper's)"), ("generalist_state_body_frame", "body frame"))
FORGETTING = "forgetting"


def extract(run_dir: Path) -> dict:
    """{env_steps: [...], <val key>: [...], sequence, sequence_steps} of one run."""
    rows = [r for r in read_metrics(run_dir / "metrics.jsonl") if "val_score" in r]
    keys = sorted({k for r in rows for k in r if k.startswith("val_") and k != "val_seconds"})
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text()) or {}
    tasks = cfg.get("tasks") or {}
    return {"run": run_dir.name, "env_steps": [r["env_steps"] for r in rows],
            **{k: [r.get(k) for r in rows] for k in keys},
            "sequence": tasks.get("sequence") or [], "sequence_steps": tasks.get("sequence_steps") or 0}


def refresh(runs_dir: Path, curves: Path = CURVES) -> list[Path]:
    curves.mkdir(parents=True, exist_ok=True)
    names = [n for n, _ in SWITCHING + FRAMES]
    wrote = []
    for d in sorted(runs_dir.glob("*")):
        seedless = d.name.rsplit("_s", 1)[0]
        if (seedless in names or FORGETTING in (d.name, seedless)) and (d / "metrics.jsonl").is_file():
            curve = extract(d)
            if curve["env_steps"]:
                path = curves / f"{d.name}.json"
                path.write_text(json.dumps(curve) + "\n")
                wrote.append(path)
    return wrote


def _load(name: str, curves: Path) -> dict | None:
    p = curves / f"{name}.json"
    return json.loads(p.read_text()) if p.is_file() else None


def plot_rows(rows, title: str, out: Path, curves: Path = CURVES) -> Path | None:
    """Validation S_pw over env-steps of the rows ((experiment, label), ...), in- and out-of-family."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [(label, i, c) for i, (name, label) in enumerate(rows)
            for c in (json.loads(p.read_text()) for p in sorted(curves.glob(f"{name}_s*.json")))]
    if not runs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=110)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    seen = set()
    for label, i, c in runs:
        x = [s / 1e6 for s in c["env_steps"]]
        for ax, fam in zip(axes, ("in", "oof")):
            ax.plot(x, c[f"val_{fam}_s_pw"], color=colors[i], marker=".", lw=1,
                    label=None if label in seen else label)
        seen.add(label)
    for ax, part in zip(axes, ("in-family validation tracks", "out-of-family validation tracks")):
        ax.set_title(part, fontsize=10)
        ax.set_xlabel("env-steps [M]")
        ax.set_ylabel("validation S_pw")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{title} (one line per seed; validation set, never a test set)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def forgetting_seeds(curves: Path = CURVES) -> list[tuple[int, dict]]:
    """The forgetting run's curves by seed: forgetting.json is `agileflight train
    configs/experiments/forgetting.yaml` (its config's seed 0), forgetting_s<k>.json is
    `agileflight experiment run forgetting --seeds k`."""
    found = [] if (c := _load(FORGETTING, curves)) is None else [(0, c)]
    for p in sorted(curves.glob(f"{FORGETTING}_s*.json")):
        if (k := p.stem.removeprefix(f"{FORGETTING}_s")).isdigit() and int(k) not in dict(found):
            found.append((int(k), json.loads(p.read_text())))
    return sorted((k, c) for k, c in found if c["sequence"])


def plot_forgetting(out: Path, curves: Path = CURVES) -> Path | None:
    seeds = forgetting_seeds(curves)
    if not seeds:
        return None
    c = seeds[0][1]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10.5, 4), dpi=110)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    step = c["sequence_steps"] / 1e6
    for i, track in enumerate(c["sequence"]):
        ax.axvspan(i * step, (i + 1) * step, color=colors[i], alpha=0.08)
    for j, (seed, run) in enumerate(seeds):
        x = [s / 1e6 for s in run["env_steps"]]
        for i, track in enumerate(run["sequence"]):
            ax.plot(x, run.get(f"val_track_{track}_success", [None] * len(x)), color=colors[i], marker=".",
                    lw=1.2, ls=("-", "--", ":", "-.")[j % 4],
                    label=f"{track} (trained {i * step:.1f}-{(i + 1) * step:.1f}M), seed {seed}")
    ax.set_xlabel("env-steps [M]")
    ax.set_ylabel("success rate (validation runs)")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Catastrophic forgetting: the core tracks trained one after another", fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs-dir", default=str(ROOT / "runs"), help="where the runs live (default: runs)")
    args = ap.parse_args(argv)
    for p in refresh(Path(args.runs_dir)):
        print(f"curves: {p.relative_to(ROOT)}")
    for fig in (plot_rows(SWITCHING, "Switching rules over training", OUT / "switching_curves.png"),
                plot_rows(FRAMES, "The observation's frame over training", OUT / "frame_curves.png"),
                plot_forgetting(OUT / "forgetting.png")):
        if fig:
            print(f"figure: {fig.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
