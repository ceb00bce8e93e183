"""The mean of several checkpoints' networks: weight averaging over one run's snapshots.

    python scripts/average_checkpoints.py A.pt B.pt [C.pt ...] --out MEAN.pt

A policy's success on one track is nearly all or nothing, and which tracks of its own
training mix a run fails changes from one snapshot to the next (docs/own_distribution/):
averaging the weights of late snapshots of one run, which lie close together, is a cheap test
of whether those failures are the noise of the last updates. The actor's and the critic's
parameters are averaged; the normalizer, the config and the counters are the last
checkpoint's (its statistics cover the data of all the others, and late in a run they move
little). The output has the training checkpoint's format, so `agileflight eval`, `render` and
`train --init-from` read it; `averaged_from` names its sources.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agileflight.rl.checkpoint import load_checkpoint, save_atomic  # noqa: E402

# what must agree for the weights to mean the same thing: the network and what it observes
SAME = (("ppo", "network"), ("env", "observation_frame"), ("env", "gates_observed"), ("env", "observation"))


def average(paths: list[str | Path]) -> dict:
    """The averaged checkpoint of `paths` (at least two), or a ValueError naming the first one that
    does not fit the first (another network, another observation)."""
    if len(paths) < 2:
        raise ValueError(f"need at least two checkpoints to average, got {len(paths)}")
    ckpts = [load_checkpoint(p) for p in paths]
    for path, c in zip(paths[1:], ckpts[1:]):
        for section, key in SAME:
            a, b = (x["config"].get(section, {}).get(key) for x in (ckpts[0], c))
            if a != b:
                raise ValueError(f"{path}: {section}.{key} is {b!r}, {paths[0]} has {a!r}: their weights do not "
                                 "average")
        for net in ("actor", "critic"):
            mine, theirs = c["ppo"][net], ckpts[0]["ppo"][net]
            if mine.keys() != theirs.keys() or any(mine[k].shape != theirs[k].shape for k in mine):
                raise ValueError(f"{path}: its {net} has other layers than {paths[0]}'s")
    out = dict(ckpts[-1])
    out["ppo"] = dict(ckpts[-1]["ppo"])
    for net in ("actor", "critic"):
        out["ppo"][net] = {k: torch.stack([c["ppo"][net][k].to(torch.float64) for c in ckpts]).mean(0)
                           .to(ckpts[-1]["ppo"][net][k].dtype) for k in ckpts[-1]["ppo"][net]}
    out["averaged_from"] = [{"path": str(p), "env_steps": int(c.get("env_steps", 0))} for p, c in zip(paths, ckpts)]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoints", nargs="+", help="two or more checkpoints of one run")
    ap.add_argument("--out", required=True, help="where the averaged checkpoint goes")
    args = ap.parse_args(argv)
    try:
        payload = average(args.checkpoints)
    except (ValueError, FileNotFoundError) as e:
        raise SystemExit(f"average_checkpoints: {e}") from None
    save_atomic(args.out, payload)
    steps = ", ".join(f"{s['env_steps'] / 1e6:.1f}M" for s in payload["averaged_from"])
    print(f"wrote {args.out}: the mean of {len(args.checkpoints)} checkpoints ({steps})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
