"""`agileflight eval --checkpoint CKPT --tracks ...`: success, lap times and S_pw on a track set."""
from __future__ import annotations

import json
import re
from pathlib import Path


def _eval(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from agileflight.eval.evaluate import evaluate, load_policy
    from agileflight.eval.metrics import fmt_s
    from agileflight.progress import progress
    from agileflight.tracks.library import resolve_tracks

    console = Console(stderr=bool(args.json == "-"))
    groups = [(spec, resolve_tracks([spec])) for spec in args.tracks]  # each --tracks entry is a set
    tracks = [t for _, ts in groups for t in ts]
    policy = load_policy(args.checkpoint, args.device)
    if args.gate_distance_cap is not None:  # EnvConfig checks the value; the error names the flag
        import dataclasses

        from agileflight.config import ConfigError

        try:
            policy.env_cfg = dataclasses.replace(policy.env_cfg, gate_distance_cap=args.gate_distance_cap)
        except ConfigError as e:
            raise ConfigError(f"--gate-distance-cap: {e}") from None
    # All runs of all tracks fly as one batch, so the flight's progress is over control steps.
    with progress(args.quiet) as bar:
        task = bar.add_task(f"flying {len(tracks)} tracks x {args.runs} runs, control steps", total=args.steps)
        result = evaluate(policy, tracks, runs=args.runs, steps=args.steps, seed=args.seed, record=bool(args.plot),
                          progress=lambda t, n: bar.update(task, completed=t))
    traj = result.pop("_trajectories", None)
    crashed = result.pop("_crashed", None)

    table = Table(title=f"{Path(args.checkpoint).name}: {len(tracks)} tracks, {args.runs} runs each, seed {args.seed}")
    for col in ("track", "success", "crash", "fastest lap [s]", "mean lap [s]", "± std", "score"):
        table.add_column(col, justify="left" if col == "track" else "right")
    for t in result["tracks"]:
        table.add_row(t["name"], f"{t['success_rate']:.0%}", f"{t['crash_rate']:.0%}", fmt_s(t["fastest_lap_s"]),
                      fmt_s(t["mean_lap_s"]), fmt_s(t["std_lap_s"]), f"{t['score']:.4f}")
    console.print(table)
    if len(groups) > 1:  # e.g. both test sets: each set's figures, side by side
        from agileflight.eval.metrics import overall

        result["sets"], start = [], 0
        for spec, ts in groups:
            part = {"name": spec, "num_tracks": len(ts), **overall(result["tracks"][start:start + len(ts)])}
            start += len(ts)
            result["sets"].append(part)
            console.print(f"{spec}: S_pw {part['s_pw']:.4f}   success {part['success_rate']:.1%}   "
                          f"tracks flown {part['tracks_flown']}/{len(ts)}")
    console.print(f"{'all: ' if len(groups) > 1 else ''}S_pw {result['s_pw']:.4f}   success {result['success_rate']:.1%}   "
                  f"tracks flown {result['tracks_flown']}/{len(tracks)}")

    if args.json:
        text = json.dumps(result, indent=1)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(text + "\n")
            console.print(f"wrote {args.json}")
    if args.plot:
        from agileflight.eval.plot import plot_trajectories

        out = Path(args.plot)
        with progress(args.quiet) as bar:
            for i, (track, summary) in bar.track(list(enumerate(zip(tracks, result["tracks"]))),
                                                 description="drawing tracks"):
                rows = slice(i * args.runs, (i + 1) * args.runs)
                name = re.sub(r"[^A-Za-z0-9_.-]+", "_", track.name)
                plot_trajectories(track, traj[:, rows], crashed[rows], summary, out / f"{i:02d}_{name}.png")
        console.print(f"wrote {len(tracks)} pictures to {out}/")
    return 0


def register(sub) -> None:
    p = sub.add_parser("eval", help="evaluate a checkpoint on a track set: success, lap times, S_pw",
                       description="The paper's protocol: deterministic policy, jittered starts, RUNS runs per "
                       "track of STEPS control steps. S_pw = mean over tracks of success rate x mean 1/lap.")
    p.add_argument("--checkpoint", required=True, help="a checkpoint file (.pt) from train or pull")
    p.add_argument("--tracks", nargs="+", required=True,
                   help="library names (splits), YAML files, folders or globs, e.g. configs/testset; "
                   "several sets (configs/testset configs/testset_oof) are also reported one by one")
    p.add_argument("--runs", type=int, default=25, help="runs per track (default 25)")
    p.add_argument("--steps", type=int, default=1000, help="control steps per run (default 1000 = 20 s)")
    p.add_argument("--seed", type=int, default=0, help="seed of the start jitter (default 0)")
    p.add_argument("--json", metavar="OUT", help="write the result as JSON (- for stdout)")
    p.add_argument("--plot", metavar="DIR", help="write a top-view picture per track with its trajectories")
    p.add_argument("--device", default="cpu", help="torch device of the policy and simulator (default cpu)")
    p.add_argument("--gate-distance-cap", type=float, metavar="M",
                   help="observe gates farther than M metres as if at M (env.gate_distance_cap; default: the "
                   "checkpoint's own setting, 0 = off): for layouts larger than the arena the policy trained in")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bars (they are drawn on stderr, and only when it is a terminal)")
    p.set_defaults(func=_eval)
