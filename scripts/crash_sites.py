"""Where a policy crashes: fly each track once with the deterministic policy from its start
(evaluation's nominal drone, no jitter; agileflight.viz.flight.fly) and, for every flight that
ends in a crash, say what it hit and where the drone was against the gate it was flying at:
along that gate's pass direction (0: in its plane), across it horizontally and above its centre
[m], its speed, and the angle between its velocity and the gate's pass direction.

    python scripts/crash_sites.py CHECKPOINT TRACK_OR_FOLDER ... [--json OUT]

Use it on tracks of your own, never to tune on a test set.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import torch

from agileflight.eval.evaluate import load_policy
from agileflight.tracks.library import resolve_tracks
from agileflight.viz.flight import fly


def crash_site(flight) -> dict:
    """The drone's last recorded state against the gate it was flying at."""
    t = flight.track
    g = int(flight.next_gate[-1])
    centre = np.asarray(t.positions[g], dtype=float)
    d = np.asarray(t.pass_directions[g], dtype=float)
    rel = flight.pos[-1].astype(float) - centre
    along = float(rel @ d)
    across = rel - along * d
    v = flight.vel[-1].astype(float)
    speed = float(np.linalg.norm(v))
    angle = math.degrees(math.acos(np.clip(v @ d / max(speed, 1e-9), -1.0, 1.0)))
    return {"track": t.name, "crash": flight.crash, "steps": flight.steps, "gates_passed": int((flight.passed >= 0).sum()),
            "next_gate": g, "along_m": along, "across_m": float(np.linalg.norm(across[:2])), "above_m": float(rel[2]),
            "speed_m_s": speed, "angle_to_pass_deg": angle}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("tracks", nargs="+", help="library names, track YAML files or folders of them")
    ap.add_argument("--max-steps", type=int, default=1500)
    ap.add_argument("--laps", type=int, default=2)
    ap.add_argument("--json", help="write every crash site here")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.checkpoint)
    tracks = resolve_tracks(args.tracks)
    sites = []
    for t in tracks:
        f = fly(policy, t, max_steps=args.max_steps, laps=args.laps)
        if not f.crash:
            continue
        s = crash_site(f)
        sites.append(s)
        print(f"{s['track']:20s} {s['crash']:6s} after {s['steps']:4d} steps, {s['gates_passed']:2d} gates; at gate "
              f"{s['next_gate']:2d}: along {s['along_m']:+.2f} across {s['across_m']:.2f} above {s['above_m']:+.2f} m, "
              f"{s['speed_m_s']:.1f} m/s, {s['angle_to_pass_deg']:.0f} deg off its pass direction")
    in_plane = [s for s in sites if s["crash"] == "gate" and abs(s["along_m"]) < 0.5]
    print(f"{len(sites)} of {len(tracks)} flights crash; {len(in_plane)} of them into the frame of the gate they fly at, "
          "within 0.5 m of its plane")
    if args.json:
        Path(args.json).write_text(json.dumps({"checkpoint": args.checkpoint, "tracks": len(tracks), "sites": sites},
                                              indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
