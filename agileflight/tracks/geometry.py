"""Geometry shared by the generators and the validator: curvature, reference paths, frames.

All functions are vectorized numpy over points and gates; none loops over path samples.
"""
from __future__ import annotations

import numpy as np


def pairwise_min_distance(points: np.ndarray) -> tuple[float, int, int]:
    """Smallest distance between two of `points` [N, D] and the pair (i < j) that has it."""
    n = len(points)
    if n < 2:
        return float("inf"), -1, -1
    diff = points[:, None, :] - points[None, :, :]
    d2 = np.einsum("ijk,ijk->ij", diff, diff)
    np.fill_diagonal(d2, np.inf)
    k = int(np.argmin(d2))
    i, j = sorted(divmod(k, n))
    return float(np.sqrt(d2[i, j])), i, j


def _cross_norm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a x b| over the last axis (np.cross is slow on small arrays)."""
    cx = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    cy = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    cz = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.sqrt(cx * cx + cy * cy + cz * cz)


def _norm(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...k,...k->...", a, a))


def polyline_curvature(points: np.ndarray, closed: bool = True) -> np.ndarray:
    """Menger curvature (1/m) at each vertex of a polyline [K, 3]: 1 / circumradius of
    the vertex and its two neighbours. Open polylines get 0 at both ends."""
    if closed:
        a, b, c = np.roll(points, 1, axis=0), points, np.roll(points, -1, axis=0)
    else:
        a, b, c = points[:-2], points[1:-1], points[2:]
    ab, bc, ac = b - a, c - b, c - a
    cross = _cross_norm(ab, bc)
    denom = _norm(ab) * _norm(bc) * _norm(ac)
    kappa = np.where(denom > 1e-12, 2.0 * cross / np.maximum(denom, 1e-12), 0.0)
    if not closed:
        kappa = np.concatenate([[0.0], kappa, [0.0]])
    return kappa


def yaw_direction(yaw: np.ndarray | float) -> np.ndarray:
    yaw = np.asarray(yaw, dtype=np.float64)
    return np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=-1)


def gate_offsets(points: np.ndarray, centers: np.ndarray, yaws: np.ndarray) -> np.ndarray:
    """[G, 2]: where point g passes gate g, metres from its centre across (left of the pass
    direction positive) and up."""
    rel = np.asarray(points, dtype=np.float64) - np.asarray(centers, dtype=np.float64)
    yaws = np.asarray(yaws, dtype=np.float64)
    across = -np.sin(yaws) * rel[:, 0] + np.cos(yaws) * rel[:, 1]
    return np.stack([across, rel[:, 2]], axis=1)


def hermite_segments(p0: np.ndarray, d0: np.ndarray, p1: np.ndarray, d1: np.ndarray,
                     samples: int = 32, scales: tuple[float, ...] = (0.75, 1.0, 1.5, 2.0, 3.0)
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The gentlest cubic Hermite turn from p0 [S,3] leaving along unit d0 to p1 arriving
    along unit d1: the reference path for tracks that carry no spline.

    Tangent magnitudes are `scales` times the chord; per segment the scale with the smallest
    peak curvature wins (a split-S needs a longer tangent than a gentle bend).
    Returns points [S, samples, 3] and curvature [S, samples].
    """
    chord = np.linalg.norm(p1 - p0, axis=-1)[:, None, None, None]
    c = np.asarray(scales)[None, :, None, None]
    m0, m1 = d0[:, None, None, :] * chord * c, d1[:, None, None, :] * chord * c
    t = np.linspace(0.0, 1.0, samples)[None, None, :, None]
    t2, t3 = t * t, t * t * t
    q0, q1 = p0[:, None, None, :], p1[:, None, None, :]
    pos = (2 * t3 - 3 * t2 + 1) * q0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * q1 + (t3 - t2) * m1
    vel = (6 * t2 - 6 * t) * q0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * q1 + (3 * t2 - 2 * t) * m1
    acc = (12 * t - 6) * q0 + (6 * t - 4) * m0 + (-12 * t + 6) * q1 + (6 * t - 2) * m1
    speed = _norm(vel)
    kappa = _cross_norm(vel, acc) / np.maximum(speed, 1e-9) ** 3  # [S, C, samples]
    # Turning angle per metre between samples: catches a cusp (the curve stops and reverses
    # between two samples), where the analytic value at the samples stays finite or zero.
    unit = vel / np.maximum(speed, 1e-12)[..., None]
    cos = np.clip(np.einsum("...k,...k->...", unit[..., 1:, :], unit[..., :-1, :]), -1.0, 1.0)
    ds = _norm(np.diff(pos, axis=-2))
    turning = np.arccos(cos) / np.maximum(ds, 1e-9)
    kappa[..., 1:] = np.maximum(kappa[..., 1:], turning)
    best = np.argmin(kappa.max(axis=2), axis=1)
    rows = np.arange(len(p0))
    return pos[rows, best], kappa[rows, best]


def frame_distance(points: np.ndarray, centers: np.ndarray, yaws: np.ndarray,
                   half_size: float, frame_width: float) -> np.ndarray:
    """Distance [P, G] from each point to each gate's frame, a thin square ring in the gate's
    vertical plane between half_size and half_size + frame_width from the centre.

    A point inside the opening is as far from the frame as from the opening's edge, so a
    path through any gate's opening stays clear; a path through the ring does not.
    """
    d = points[:, None, :] - centers[None, :, :]
    c, s = np.cos(yaws)[None, :], np.sin(yaws)[None, :]
    normal = d[..., 0] * c + d[..., 1] * s
    lateral = np.abs(-d[..., 0] * s + d[..., 1] * c)
    vertical = np.abs(d[..., 2])
    cheb = np.maximum(lateral, vertical)
    outer = half_size + frame_width
    inside = np.maximum(half_size - cheb, 0.0)
    outside = np.hypot(np.maximum(lateral - outer, 0.0), np.maximum(vertical - outer, 0.0))
    in_plane = np.where(cheb < half_size, inside, outside)
    return np.hypot(normal, in_plane)


def resample_closed(points: np.ndarray, count: int) -> np.ndarray:
    """`count` points at equal arc length along a closed polyline (first point kept)."""
    loop = np.vstack([points, points[:1]])
    seg = np.linalg.norm(np.diff(loop, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    target = np.linspace(0.0, s[-1], count, endpoint=False)
    return np.stack([np.interp(target, s, loop[:, k]) for k in range(3)], axis=1)


def _pair_directions(positions: np.ndarray, yaws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit horizontal ways from each gate to the next [G, 2] and pass directions [G, 2]."""
    pos = np.asarray(positions, dtype=float)
    d = np.roll(pos, -1, axis=0)[:, :2] - pos[:, :2]
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)  # a stacked pair: zero, no flag
    return d, yaw_direction(np.asarray(yaws, dtype=float))[..., :2]


def _facing_away(d: np.ndarray, n: np.ndarray) -> np.ndarray:
    """[G] bool: gate i+1's pass direction more than 90 deg off the way d[i] onto it."""
    return (d * np.roll(n, -1, axis=0)).sum(1) < 0


def far_side_entries(positions: np.ndarray, yaws: np.ndarray) -> np.ndarray:
    """[G] bool per consecutive gate pair (i, i+1) of a closed track: gate i+1 faces away from
    the way from gate i (more than 90 deg off it, horizontally), so the drone arrives on its
    far side and has to fly round its frame to come back through it."""
    return _facing_away(*_pair_directions(positions, yaws))


def turn_backs(positions: np.ndarray, yaws: np.ndarray) -> np.ndarray:
    """[G] bool per consecutive gate pair (i, i+1) of a closed track: the way from gate i to
    gate i+1 (horizontal) is more than 90 deg off gate i's pass direction or off gate i+1's,
    so the drone cannot fly straight on from one to the next: the next gate lies behind or
    beside the last (a hairpin, a loop) or must be entered from the far side of the line."""
    d, n = _pair_directions(positions, yaws)
    return ((d * n).sum(1) < 0) | _facing_away(d, n)
