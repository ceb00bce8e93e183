"""Where a policy's lap loses time: its gate-to-gate times beside a lap-time bound's.

    python scripts/segment_times.py models/st_splits_opening/model.pt splits \
        --bound models/st_splits/lap_time_bound.json [--laps 4] [--json OUT]

Flies the track from its start with the deterministic policy (as `agileflight replay`), for
`laps` laps, and times each segment (gate i to gate i+1, by the control steps in which the
gates were passed) of its fastest flying lap (the first lap, which starts from a hover, is
left out). `--bound` is the JSON of `scripts/lap_time_bound.py` for the same track and drone;
its segments are the point mass's. Per segment: both times, the time lost, and where the
policy passed the segment's first gate (metres from its centre, across and up).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.eval.evaluate import load_policy  # noqa: E402
from agileflight.tracks.geometry import gate_offsets  # noqa: E402
from agileflight.tracks.library import resolve_tracks  # noqa: E402
from agileflight.viz.flight import fly  # noqa: E402


def flying_laps(passed: np.ndarray, num_gates: int, dt: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each complete lap after the first, from the per-step passed gates: its segment times [s]
    and the steps at which its gates 0 .. num_gates-1 were passed."""
    steps = np.where(passed >= 0)[0]
    gates = passed[steps]
    starts = [k for k in np.where(gates == 0)[0] if k + num_gates < len(gates)]
    laps = []
    for k in starts[1:]:
        if list(gates[k:k + num_gates + 1]) == list(range(num_gates)) + [0]:
            laps.append((np.diff(steps[k:k + num_gates + 1]) * dt, steps[k:k + num_gates]))
    return laps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("track")
    ap.add_argument("--bound", required=True, help="scripts/lap_time_bound.py's JSON for this track and drone")
    ap.add_argument("--laps", type=int, default=4, help="laps to fly (default 4: three flying laps)")
    ap.add_argument("--json", help="also write the figures as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.checkpoint)
    track = resolve_tracks([args.track])[0]
    bound = json.loads(Path(args.bound).read_text())
    rows = [t for t in bound["tracks"] if t["track"] == track.name]
    if not rows:
        raise SystemExit(f"{args.bound}: no bound for track {track.name!r}")
    if bound["quad"] != policy.env_cfg.sim.quad:
        raise SystemExit(f"{args.bound} is for the {bound['quad']}, the policy flies the {policy.env_cfg.sim.quad}")
    ref = np.array(rows[0]["segments_s"])
    ref_offsets = np.array(rows[0].get("pass_offsets_m", [[np.nan, np.nan]] * len(ref)))
    flight = fly(policy, track, max_steps=int(args.laps * 20 / policy.env_cfg.sim.control_dt), laps=args.laps)
    laps = flying_laps(flight.passed, track.num_gates, flight.dt)
    if not laps:
        raise SystemExit(f"{track.name}: no complete flying lap ({flight.crash or 'too few laps'})")
    best, steps = min(laps, key=lambda lap: lap[0].sum())
    offsets = gate_offsets(flight.pos[steps], track.positions, track.yaws)
    print(f"{track.name}: fastest flying lap {best.sum():.2f} s of {len(laps)} (by gate-pass steps), "
          f"bound {ref.sum():.3f} s")
    print("  segment   policy [s]   bound [s]   lost [s]   first gate passed across, up [m]: policy | bound")
    for i, (t, b) in enumerate(zip(best, ref)):
        print(f"  {i} -> {(i + 1) % track.num_gates}     {t:7.2f}     {b:8.3f}    {t - b:+7.3f}"
              f"     {offsets[i, 0]:+.2f}, {offsets[i, 1]:+.2f} | {ref_offsets[i, 0]:+.2f}, {ref_offsets[i, 1]:+.2f}")
    if args.json:
        out = {"checkpoint": args.checkpoint, "track": track.name, "bound": args.bound,
               "lap_s": float(best.sum()), "bound_lap_s": float(ref.sum()), "segments_s": best.round(3).tolist(),
               "bound_segments_s": ref.tolist(), "pass_offsets_m": offsets.round(3).tolist(),
               "flying_laps_s": [round(float(lap[0].sum()), 3) for lap in laps]}
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
