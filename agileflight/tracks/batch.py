"""Many tracks as one padded batch of gates for the simulator."""
from __future__ import annotations

import numpy as np

from agileflight.tracks.track import Track


def stack_tracks(tracks: list[Track], device="cpu", max_gates: int | None = None):
    """`Gates` (agileflight.sim.gates) of the tracks, padded to the largest gate count.

    Padding repeats each track's last gate and is False in `mask`; tensors are float32
    (count long, mask bool) on `device`. `max_gates` fixes the padded width (an error if a
    track has more gates), so batches of different tracks keep one shape.
    """
    import torch

    from agileflight.sim.gates import Gates

    if not tracks:
        raise ValueError("stack_tracks: no tracks")
    counts = np.array([t.num_gates for t in tracks])
    width = int(counts.max()) if max_gates is None else int(max_gates)
    if counts.max() > width:
        worst = tracks[int(np.argmax(counts))]
        raise ValueError(f"stack_tracks: track {worst.name} has {worst.num_gates} gates > max_gates={width}")
    n = len(tracks)
    centers = np.empty((n, width, 3))
    yaws = np.empty((n, width))
    for i, t in enumerate(tracks):
        g = t.num_gates
        centers[i, :g], yaws[i, :g] = t.positions, t.yaws
        centers[i, g:], yaws[i, g:] = t.positions[-1], t.yaws[-1]
    mask = np.arange(width)[None, :] < counts[:, None]
    f32 = dict(dtype=torch.float32, device=device)
    return Gates(
        centers=torch.as_tensor(centers, **f32),
        yaws=torch.as_tensor(yaws, **f32),
        mask=torch.as_tensor(mask, dtype=torch.bool, device=device),
        count=torch.as_tensor(counts, dtype=torch.long, device=device),
        half_size=torch.as_tensor([t.gate_size / 2 for t in tracks], **f32),
        bounds=torch.as_tensor(np.stack([t.bounds for t in tracks]), **f32),
    )
