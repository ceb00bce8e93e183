"""agileflight against crazyflow (JAX + MuJoCo): env-steps/s at the same drone counts and control step.

    python -m agileflight.bench.peers --python .venv-peers/bin/python [--envs 1 256 4096]
        [--seconds S] [--repeats R] [--json]

(`make bench-peers` builds `.venv-peers` with crazyflow and runs this.) crazyflow is never imported
here: its side runs `crazyflow_peer.py`, a standalone script, with the peers venv's python. Every
(simulator, drone count) pair gets a fresh process; each figure is the median over the timed
repeats. One env-step is one 0.02 s body-rate control step of one drone: agileflight with its RK4
sub-steps, gate checks and crash resets (`agileflight.bench.sim.measure`), crazyflow with 10
physics steps at 500 Hz in `Control.body_rate` mode (see crazyflow_peer.py). Both run on the CPU,
by default each pinned to one core (--threads).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

PEER_SCRIPT = Path(__file__).resolve().with_name("crazyflow_peer.py")


def _last_json(out: subprocess.CompletedProcess, what: str) -> dict:
    if out.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {out.returncode}):\n{out.stderr[-2000:]}")
    lines = [ln for ln in out.stdout.strip().splitlines() if ln.startswith("{")]
    if not lines:
        raise RuntimeError(f"{what} printed no result:\n{out.stdout[-1000:]}\n{out.stderr[-2000:]}")
    return json.loads(lines[-1])


def _pin(threads: int):
    """preexec_fn giving a child the first `threads` CPUs of ours (None: all of them, unpinned)."""
    if not threads or not hasattr(os, "sched_setaffinity"):
        return None
    cpus = set(sorted(os.sched_getaffinity(0))[:threads])
    return lambda: os.sched_setaffinity(0, cpus)


def run_agileflight(envs: int, args) -> dict:
    spec = dict(envs=envs, seconds=args.seconds, repeats=args.repeats, compile=not args.no_compile,
                device="cpu", threads=args.threads)
    out = subprocess.run([sys.executable, "-m", "agileflight.bench.sim", json.dumps(spec)],
                         capture_output=True, text=True, timeout=args.timeout, preexec_fn=_pin(args.threads))
    return _last_json(out, f"agileflight at {envs} drones")


def run_crazyflow(envs: int, args) -> dict:
    spec = dict(envs=envs, seconds=args.seconds, repeats=args.repeats, integrator=args.integrator)
    env = dict(os.environ, JAX_PLATFORMS="cpu", SCIPY_ARRAY_API="1")
    # -P and a cwd outside the repository: neither agileflight/bench/ (the script's folder) nor the
    # checkout go on sys.path, so nothing of agileflight can be imported there by accident.
    python = os.path.abspath(args.python)  # abspath, not resolve: the venv's symlink must stay
    out = subprocess.run([python, "-P", str(PEER_SCRIPT), json.dumps(spec)], capture_output=True,
                         text=True, timeout=args.timeout, env=env, cwd=PEER_SCRIPT.anchor,
                         preexec_fn=_pin(args.threads))
    return _last_json(out, f"crazyflow at {envs} drones")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m agileflight.bench.peers", description=__doc__.split("\n")[0])
    p.add_argument("--python", required=True, help="python of the venv with crazyflow (e.g. .venv-peers/bin/python)")
    p.add_argument("--envs", type=int, nargs="+", default=[1, 256, 4096], help="drone counts (default: 1 256 4096)")
    p.add_argument("--seconds", type=float, default=2.0, help="length of one timed repeat (default: 2)")
    p.add_argument("--repeats", type=int, default=5, help="timed repeats; the median is reported (default: 5)")
    p.add_argument("--integrator", choices=("rk4", "euler"), default="rk4",
                   help="crazyflow integrator (default rk4, as agileflight; euler is crazyflow's default)")
    p.add_argument("--no-compile", action="store_true", help="agileflight: eager sub-step instead of the compiled one")
    # One core each by default: on a shared machine torch's all-core default can be >100x slower
    # (OpenMP threads waiting on each other), which would compare contention, not simulators.
    p.add_argument("--threads", type=int, default=1,
                   help="CPUs per simulator: agileflight torch threads, and both processes pinned to "
                        "that many CPUs (XLA sizes its pool from the affinity); 0 = all, unpinned (default: 1)")
    p.add_argument("--timeout", type=float, default=900, help="seconds allowed per subprocess (default: 900)")
    p.add_argument("--json", action="store_true", help="print one JSON document instead of the table")
    return p


def format_table(rows: list[dict]) -> str:
    lines = [f"{'envs':>6}  {'agileflight env-steps/s':>24}  {'crazyflow env-steps/s':>22}  {'ratio':>7}"]
    for r in rows:
        lines.append(f"{r['envs']:>6}  {r['agileflight']:>24,.0f}  {r['crazyflow']:>22,.0f}  {r['ratio']:>6.2f}x")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if not Path(args.python).exists():
        raise SystemExit(f"no python at {args.python}: build it with `make bench-peers`")
    rows, meta = [], {}
    if not args.json:
        print(format_table([]), flush=True)
    for n in args.envs:
        a = run_agileflight(n, args)
        c = run_crazyflow(n, args)
        meta = {k: c[k] for k in ("crazyflow", "jax", "control", "dynamics", "integrator", "physics_hz", "substeps", "platform") if k in c}
        row = {"envs": n, "agileflight": a["env_steps_per_s"], "crazyflow": c["env_steps_per_s"],
               "ratio": a["env_steps_per_s"] / c["env_steps_per_s"],
               "agileflight_peak_rss_mb": a.get("peak_rss_mb"), "crazyflow_peak_rss_mb": c.get("peak_rss_mb")}
        rows.append(row)
        if not args.json:
            print(format_table([row]).splitlines()[-1], flush=True)
    if args.json:
        print(json.dumps({"control_dt_s": 0.02, "seconds": args.seconds, "repeats": args.repeats, "threads": args.threads,
                          "agileflight_compile": not args.no_compile, "peer": meta, "rows": rows}, indent=2))
    else:
        print(f"ratio = agileflight / crazyflow; median of {args.repeats} x {args.seconds:g} s; "
              f"crazyflow {meta.get('crazyflow', '?')} (jax {meta.get('jax', '?')}), {meta.get('control')} control, "
              f"{meta.get('dynamics')} dynamics, {meta.get('integrator')} at {meta.get('physics_hz')} Hz "
              f"({meta.get('substeps')} steps per 0.02 s), {meta.get('platform')}, "
              f"{args.threads or 'all'} CPU(s) each")
    return 0


if __name__ == "__main__":
    sys.exit(main())
