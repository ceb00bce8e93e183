"""How a policy flies a track: speed, and how often each action is at its limit.

    python scripts/flight_stats.py models/st_splits/model.pt splits [--runs 8] [--steps 600] [--json OUT]

Flies `runs` jittered starts with the deterministic policy (as `agileflight eval`) and
reports, over the steps after the first 100 (the start), the mean and top speed and the
share of steps in which each action component is within 2 % of its bound: thrust at its
maximum, body-rate commands at +-max_rates. A thrust-bound policy flies at full thrust most
of the time; a rate-bound one saturates its rate commands.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.envs.racing import RacingEnv  # noqa: E402
from agileflight.eval.evaluate import evaluation_env_config, load_policy  # noqa: E402
from agileflight.tracks.library import resolve_tracks  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("track")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the figures as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.checkpoint)
    track = resolve_tracks([args.track])[0]
    env = RacingEnv(evaluation_env_config(policy.env_cfg, args.steps, (0.8, 0.8, 0.6), False),
                    [track] * args.runs, "cpu", seed=args.seed)
    obs = env.reset(training=False)
    actions, speed = [], []
    for _ in range(args.steps):
        a, _ = policy.ppo.act(obs, deterministic=True)
        obs, _, _, _, _ = env.step(a)
        actions.append(a.clamp(-1, 1).numpy())
        speed.append(env.sim.state.vel.norm(dim=-1).numpy())
    a, v = np.array(actions)[100:], np.array(speed)[100:]
    thrust = (a[..., 0] + 1) / 2  # the collective command as a share of the motors' full thrust
    out = {"checkpoint": args.checkpoint, "track": track.name, "runs": args.runs, "steps": args.steps,
           "seed": args.seed, "speed_mean": float(v.mean()), "speed_top": float(v.max()),
           "thrust_mean": float(thrust.mean()), "thrust_at_max": float((a[..., 0] > 0.98).mean())}
    print(f"{track.name}, {args.runs} runs: speed mean {v.mean():.2f} m/s, top {v.max():.2f} m/s")
    print(f"  thrust command mean {thrust.mean():.0%} of full; at maximum: {out['thrust_at_max']:.1%} of steps")
    for i, name in ((1, "roll rate"), (2, "pitch rate"), (3, "yaw rate")):
        share = out[f"{name.split()[0]}_rate_at_limit"] = float((np.abs(a[..., i]) > 0.98).mean())
        print(f"  {name} command at its limit: {share:.1%} of steps")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")

if __name__ == "__main__":
    main()
