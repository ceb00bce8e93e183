"""Pictures of tracks: a top view and a side view per track, several tracks as a grid."""
from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np

from agileflight.tracks.track import Track
from agileflight.tracks.validate import reference_segments


def _reference_path(track: Track) -> tuple[np.ndarray, bool]:
    """The spline when the track has one (closed), else the Hermite turns between gates."""
    if track.spline is not None:
        return np.vstack([track.spline, track.spline[:1]]), True
    pts, _, _ = reference_segments(track, samples=24)
    return pts[1:].reshape(-1, 3), False


def draw_top(ax, track: Track, frame_width: float) -> None:
    b = track.bounds
    ax.add_patch(_rect(b[0], b[1], b[3] - b[0], b[4] - b[1], ls="-", ec="0.3"))
    path, is_spline = _reference_path(track)
    ax.plot(path[:, 0], path[:, 1], color="tab:blue" if is_spline else "0.6",
            lw=1.2 if is_spline else 0.9, ls="-" if is_spline else "--", zorder=1)
    half = track.gate_size / 2 + frame_width
    arrow = max(track.gate_size, 1.0)
    for i, (p, yaw) in enumerate(zip(track.positions, track.yaws)):
        f = np.array([math.cos(yaw), math.sin(yaw)])
        lat = np.array([-f[1], f[0]])
        a, c = p[:2] - half * lat, p[:2] + half * lat
        color = "tab:red" if i == 0 else "tab:orange"
        ax.plot([a[0], c[0]], [a[1], c[1]], color=color, lw=3, solid_capstyle="butt", zorder=3)
        ax.annotate("", xy=p[:2] + arrow * f, xytext=p[:2],
                    arrowprops=dict(arrowstyle="-|>", color=color, lw=1.2, mutation_scale=9), zorder=4)
        tp = p[:2] - 0.9 * f + 0.9 * lat
        ax.text(tp[0], tp[1], str(i), fontsize=7, ha="center", va="center", zorder=5,
                bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.8))
    s, yaw = track.start_position, track.start_yaw
    ax.plot(s[0], s[1], marker="o", ms=4, color="tab:green", zorder=4)
    ax.annotate("", xy=(s[0] + 1.2 * math.cos(yaw), s[1] + 1.2 * math.sin(yaw)), xytext=(s[0], s[1]),
                arrowprops=dict(arrowstyle="-|>", color="tab:green", lw=1.2, mutation_scale=8), zorder=4)
    ax.set_xlim(b[0] - 0.5, b[3] + 0.5)
    ax.set_ylim(b[1] - 0.5, b[4] + 0.5)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=6)


def draw_side(ax, track: Track, frame_width: float) -> None:
    b = track.bounds
    ax.add_patch(_rect(b[0], b[2], b[3] - b[0], b[5] - b[2], ls="-", ec="0.3"))
    path, is_spline = _reference_path(track)
    ax.plot(path[:, 0], path[:, 2], color="tab:blue" if is_spline else "0.6",
            lw=1.0 if is_spline else 0.9, ls="-" if is_spline else "--", zorder=1)
    h = track.gate_size / 2
    for i, (p, yaw) in enumerate(zip(track.positions, track.yaws)):
        w = abs(math.sin(yaw)) * h  # the opening's extent along x seen from the side
        color = "tab:red" if i == 0 else "tab:orange"
        ax.add_patch(_rect(p[0] - w, p[2] - h, 2 * w, 2 * h, ls="-", ec=color, lw=1.2))
        ax.text(p[0], p[2] + h + 0.35, str(i), fontsize=6, ha="center", va="bottom")
    s = track.start_position
    ax.plot(s[0], s[2], marker="o", ms=3.5, color="tab:green")
    ax.set_xlim(b[0] - 0.5, b[3] + 0.5)
    ax.set_ylim(b[2] - 0.3, b[5] + 0.9)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=6)


def _rect(x, y, w, h, **kw):
    from matplotlib.patches import Rectangle

    return Rectangle((x, y), w, h, fill=False, **kw)


def plot_tracks(tracks: list[Track], out: str | Path, cols: int | None = None,
                frame_width: float = 0.25, title: str | None = None) -> Path:
    """Write a PNG: per track a top view (x-y) above a side view (x-z)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not tracks:
        raise ValueError("no tracks to plot")
    n = len(tracks)
    cols = cols or min(n, 4 if n > 9 else 3 if n > 4 else n)
    rows = math.ceil(n / cols)
    b = tracks[0].bounds
    aspect_top = (b[4] - b[1] + 1) / (b[3] - b[0] + 1)
    aspect_side = (b[5] - b[2] + 1.2) / (b[3] - b[0] + 1)
    cell_w = 4.2
    row_h = cell_w * (aspect_top + aspect_side) * 1.08 + 0.45  # the views, their gap and a title
    legend = textwrap.wrap(
        "Top view (x-y) above side view (x-z), metres. Gate: bar across the opening, arrow along the pass "
        "direction, red = gate 0. Green: start pose. Blue: the spline; dashed grey: a smooth path through the gates.",
        width=int(70 * cols))
    head, foot = (0.45 if title else 0.1), 0.15 + 0.16 * len(legend)
    height = row_h * rows + head + foot
    fig = plt.figure(figsize=(cell_w * cols, height), dpi=110)
    grid = fig.add_gridspec(rows * 2, cols, height_ratios=[aspect_top, aspect_side] * rows, hspace=0.3, wspace=0.15,
                            top=1 - head / height, bottom=foot / height, left=0.03, right=0.99)
    for k, track in enumerate(tracks):
        r, c = divmod(k, cols)
        top = fig.add_subplot(grid[2 * r, c])
        side = fig.add_subplot(grid[2 * r + 1, c])
        draw_top(top, track, frame_width)
        draw_side(side, track, frame_width)
        top.set_title(f"{track.name} ({track.num_gates} gates)", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11, y=1 - 0.12 / height)
    fig.text(0.5, 0.04 / height, "\n".join(legend), ha="center", va="bottom", fontsize=7, color="0.3")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    return out
