"""Training curves of a run: metrics.jsonl (one JSON record per log line) to a PNG."""
from __future__ import annotations

import json
import math
from pathlib import Path

from agileflight.config import ConfigError

PANELS = [("ep_return", "episode return"), ("ep_gates", "gates per episode"),
          ("success_rate", "success rate (training episodes)"), ("lap_time_best", "best lap [s]"),
          ("action_std", "action std"), ("switches", "task switches")]
# a distillation (agileflight distill) logs the imitation instead of returns
DISTILL_PANELS = [("imitation_loss_before", "imitation loss on new states"), ("ep_gates", "gates per episode"),
                  ("success_rate", "success rate (training episodes)"), ("student_share", "share flown by the student"),
                  ("lr", "regression learning rate"), ("switches", "task switches")]


def metrics_path(run: str | Path, runs_dir: str | Path = "runs") -> Path:
    """A metrics.jsonl file, a run folder holding one, or a run name under `runs_dir`."""
    for candidate in (Path(run), Path(run) / "metrics.jsonl", Path(runs_dir) / str(run) / "metrics.jsonl"):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{run}: no metrics.jsonl there, nor a run of that name in {runs_dir}/")


def read_metrics(path: str | Path) -> list[dict]:
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError as e:
                # a run still being written can end in a partial line; anything else is not a metrics file
                if f.readline() == "":
                    break
                raise ConfigError(f"{path}: line {n}: not JSON ({e.msg})") from None
    rows = [r for r in rows if isinstance(r, dict) and "env_steps" in r]
    if not rows:
        raise ConfigError(f"{path}: no records with env_steps")
    return rows


def _value(row: dict, key: str) -> float:
    v = row.get(key)
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else float("nan")  # null, NaN: a gap


VALIDATION = [("s_pw", "validation S_pw"), ("success", "validation success rate")]


def plot_training(rows: list[dict], out: str | Path, title: str = "") -> Path:
    """Six panels over env-steps: return, gates, success, best lap, action std, task switches
    (for a distillation: imitation loss, gates, success, the student's share, learning rate,
    task switches); with validation records a third row of validation S_pw and success, in-family and
    out-of-family. A run started with --init-from is drawn over the source's env-steps too."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    offset = next((r.get("init_from_env_steps", 0) for r in rows if "init_from" in r), 0)
    distill = any("imitation_loss_before" in r for r in rows)
    panels = DISTILL_PANELS if distill else PANELS
    train = [r for r in rows if ("imitation_loss_before" if distill else "ep_return") in r]
    val = [r for r in rows if "val_in_s_pw" in r]
    x = [(r["env_steps"] + offset) / 1e6 for r in train]
    xlabel = "env-steps [M]" + (f" (this run from {offset / 1e6:.1f}M, --init-from)" if offset else "")
    fig, axes = plt.subplots(3 if val else 2, 3, figsize=(12, 9 if val else 6), dpi=110)
    for ax, (key, name) in zip(axes.flat, panels):
        ax.plot(x, [_value(r, key) for r in train], lw=1)
        ax.set_title(name, fontsize=9)
    if val:
        xv = [(r["env_steps"] + offset) / 1e6 for r in val]
        for ax, (key, name) in zip(axes[2], VALIDATION):
            for family, label in (("in", "in-family"), ("oof", "out-of-family")):
                if f"val_{family}_{key}" in val[0]:
                    ax.plot(xv, [_value(r, f"val_{family}_{key}") for r in val], marker=".", lw=1, label=label)
            ax.set_title(name, fontsize=9)
            ax.legend(fontsize=7)
        axes[2][2].axis("off")
    for ax in axes.flat:
        ax.set_xlabel(xlabel, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out
