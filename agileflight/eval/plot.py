"""Top-view pictures of flown trajectories: one PNG per track, crashes marked."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from agileflight.tracks.track import Track


def plot_trajectories(track: Track, traj: np.ndarray, crashed: np.ndarray, summary: dict, out: Path) -> Path:
    """traj: [T, runs, 3] positions of this track's runs; crashed: [runs] bool."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agileflight.tracks.plot import draw_top

    fig, ax = plt.subplots(figsize=(6, 5), dpi=120)
    draw_top(ax, track, 0.25)
    for k in range(traj.shape[1]):
        xy = traj[:, k, :2]
        # drop the frozen tail after a run ended
        moving = np.any(np.abs(np.diff(xy, axis=0)) > 0, axis=1)
        end = (np.nonzero(moving)[0].max() + 2) if moving.any() else 1
        color = "tab:red" if crashed[k] else "tab:purple"
        ax.plot(xy[:end, 0], xy[:end, 1], color=color, lw=0.6, alpha=0.6, zorder=2)
        if crashed[k]:
            ax.plot(xy[end - 1, 0], xy[end - 1, 1], marker="x", color="tab:red", ms=5, zorder=6)
    lap = summary["fastest_lap_s"]
    ax.set_title(f"{track.name}: success {summary['success_rate']:.0%}, crash {summary['crash_rate']:.0%}, "
                 f"fastest lap {lap:.2f} s" if lap else f"{track.name}: success 0%, crash {summary['crash_rate']:.0%}",
                 fontsize=8)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
