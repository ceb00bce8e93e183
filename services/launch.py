"""Start and stop a whole cluster on this machine: what `make up`, `make down` and
`make workers` run.

    python -m services.launch up [--config C] [--workers N] [--run R] [--router E] [key=value ...]
    python -m services.launch workers --count N [--router E] [--run R]
    python -m services.launch down [--run R] [--timeout S]

`up` starts the router (unless one already answers at the endpoint), the learner, the task
manager and N workers as background processes, each a fresh Python process with its own
Zenoh session; logs go to runs/<run>/logs/<name>.log and pids to runs/<run>/pids/<name>.pid.
`down` sends SIGTERM (workers first, then learner and task manager, which write a final
checkpoint and their state, then the router), waits, and SIGKILLs what is left.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from agileflight.cluster.config import DEFAULT_ROUTER
from services.processes import service_env, start_module

DEFAULT_CONFIG = "configs/experiments/generalist_state.yaml"
CURRENT = ".current"  # runs/.current: the run `up` started last (default of down/status)
EXTRA = "workers"  # runs/workers/: workers started by `launch workers` for a run given by name only
WORKER_NICE = 5  # workers yield to the learner (and task manager) they share a machine with


def _start(name: str, module: str, argv: list[str], run_dir: Path, threads: int | None = None) -> int:
    """`python -m module argv` in the background, in a session of its own (it outlives `up`):
    its log in logs/<name>.log, what it prints in logs/<name>.out, its pid in pids/<name>.pid."""
    logs, pids = run_dir / "logs", run_dir / "pids"
    pids.mkdir(parents=True, exist_ok=True)
    p = start_module(module, [*argv, "--log-file", str(logs / f"{name}.log")], log=logs / f"{name}.out",
                     env=service_env(threads), detach=True)
    (pids / f"{name}.pid").write_text(f"{p.pid}\n")
    return p.pid


def _alive(pid: int) -> bool:
    """A process of ours (a services.* module) with this pid is running."""
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        try:
            os.kill(pid, 0)
        except OSError:
            return False
        return True  # no /proc: trust the pid
    if Path(f"/proc/{pid}/stat").exists() and Path(f"/proc/{pid}/stat").read_text().split(") ")[-1][:1] == "Z":
        return False
    return any(part.startswith(b"services.") for part in cmd)


def _router_answers(endpoint: str, timeout: float) -> bool:
    from services.common import open_session

    try:
        s = open_session("client", endpoint, wait_s=timeout)
    except ConnectionError:
        return False
    s.close()
    return True


def _running(run_dir: Path) -> dict[str, int]:
    out = {}
    for f in sorted((run_dir / "pids").glob("*.pid")) if (run_dir / "pids").is_dir() else []:
        try:
            pid = int(f.read_text().strip())
        except ValueError:
            continue
        if _alive(pid):
            out[f.stem] = pid
    return out


def up(args) -> int:
    from agileflight.config import ConfigError
    from agileflight.cluster.run_config import load_cluster_run_config

    overrides = list(args.overrides)
    if args.run:
        overrides.append(f"run={args.run}")
    try:
        cfg = load_cluster_run_config(args.config, overrides)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    runs = Path(args.runs_dir)
    run_dir = runs / cfg.run
    router = args.router or cfg.cluster.router
    if args.router:
        overrides.append(f"cluster.router={args.router}")
    running = _running(run_dir)
    if running:
        print(f"run {cfg.run} is already up ({', '.join(running)}): `make down` first", file=sys.stderr)
        return 1
    n = args.workers or cfg.cluster.num_workers()
    envs = cfg.cluster.slots_per_worker(cfg.num_envs, n)
    resumed = (run_dir / "checkpoints" / "latest.pt").exists()

    if _router_answers(router, 0.5):
        print(f"router: using the one already at {router}")
    else:
        _start("router", "services.router", ["--listen", router, "--lease-ms", str(cfg.cluster.lease_ms)], run_dir)
        if not _router_answers(router, 20.0):
            print(f"error: the router did not come up at {router}; see {run_dir / 'logs' / 'router.log'}", file=sys.stderr)
            _stop(run_dir, 5.0)
            return 1
    common = ["--config", args.config, "--runs-dir", str(runs), "--router", router, *overrides]
    lt = cfg.cluster.local_learner_threads(cfg.threads, n)
    _start("learner", "services.learner", [*common, f"cluster.learner_threads={lt}"], run_dir, threads=lt)
    _start("task-manager", "services.task_manager", common, run_dir, threads=1)
    for i in range(n):
        _start(f"worker-{i}", "services.worker", ["--router", router, "--run", cfg.run, "--envs", str(envs),
                                                  "--nice", str(WORKER_NICE)], run_dir, threads=1)
    runs.mkdir(parents=True, exist_ok=True)
    (runs / CURRENT).write_text(cfg.run + "\n")
    time.sleep(1.0)
    dead = [name for name in ("learner", "task-manager") if name not in _running(run_dir)]
    if dead:
        print(f"error: {', '.join(dead)} exited at once; see {run_dir / 'logs'}", file=sys.stderr)
        _stop(run_dir, 10.0)
        return 1
    print(f"run {cfg.run} {'resumed' if resumed else 'started'}: router {router}, learner, task manager, "
          f"{n} workers x {envs} slots ({cfg.num_envs} envs in the config, max_policy_lag {cfg.cluster.max_policy_lag}, "
          f"learner {lt} thread{'s' if lt > 1 else ''})")
    print(f"  files:   {run_dir}/ (logs/, checkpoints/, metrics.jsonl, tasks.jsonl)")
    print("  watch:   make status        (or: agileflight status --watch)")
    print("  more:    make workers N=2   (or on another machine: agileflight worker --router tcp/<this host>:PORT --count 2)")
    print(f"  policy:  agileflight pull --run {cfg.run} --out policy.pt")
    print("  stop:    make down")
    return 0


def workers(args) -> int:
    runs = Path(args.runs_dir)
    if args.router is None:  # the run `up` started here, if any
        from services.common import local_router

        args.router, current = local_router(runs)
        args.run = args.run or current
    run_dir = runs / (args.run or EXTRA)
    argv = ["--router", args.router, "--nice", str(WORKER_NICE)]
    if args.run:
        argv += ["--run", args.run]
    if args.envs:
        argv += ["--envs", str(args.envs)]
    running = _running(run_dir)
    names, i = [], 0
    while len(names) < args.count:
        name = f"worker-x{i}"
        if name not in running:
            _start(name, "services.worker", argv, run_dir, threads=1)
            names.append(name)
        i += 1
    print(f"{args.count} workers started ({', '.join(names)}), joining {args.run or 'the run'} at {args.router}; "
          f"logs in {run_dir / 'logs'}; stop with `make down`")
    return 0


_ORDER = (("worker-",), ("learner", "task-manager"), ("router",))


def _stop(run_dir: Path, timeout: float) -> list[str]:
    """SIGTERM in order (workers, learner + task manager, router), SIGKILL after timeout."""
    killed = []
    for group in _ORDER:
        procs = {n: p for n, p in _running(run_dir).items() if any(n.startswith(g) for g in group)}
        for pid in procs.values():
            try:
                os.kill(pid, signal.SIGTERM)
            except OSError:
                pass
        end = time.monotonic() + timeout
        while time.monotonic() < end and any(_alive(p) for p in procs.values()):
            time.sleep(0.1)
        for n, pid in procs.items():
            if _alive(pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(n)
                except OSError:
                    pass
    for f in (run_dir / "pids").glob("*.pid") if (run_dir / "pids").is_dir() else []:
        try:
            if not _alive(int(f.read_text().strip())):
                f.unlink()
        except (OSError, ValueError):
            pass
    return killed


def down(args) -> int:
    runs = Path(args.runs_dir)
    run = args.run
    if not run and (runs / CURRENT).exists():
        run = (runs / CURRENT).read_text().strip()
    dirs = [runs / run] if run else []
    if (runs / EXTRA).is_dir():
        dirs.insert(0, runs / EXTRA)
    stopped = False
    for run_dir in dirs:
        procs = _running(run_dir)
        if not procs:
            continue
        stopped = True
        print(f"stopping {run_dir.name}: {', '.join(procs)}")
        killed = _stop(run_dir, args.timeout)
        if killed:
            print(f"  killed after {args.timeout:.0f} s: {', '.join(killed)}")
    if not stopped:
        print("nothing to stop" + (f" for run {run}" if run else ""))
        return 0
    if run and (runs / run / "checkpoints" / "latest.pt").exists():
        print(f"final checkpoint: {runs / run / 'checkpoints' / 'latest.pt'}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m services.launch", description=__doc__.splitlines()[0])
    p.add_argument("--runs-dir", default="runs")
    sub = p.add_subparsers(dest="cmd", required=True)
    start = sub.add_parser("up", help="start router, learner, task manager and workers in the background")
    start.add_argument("--config", default=DEFAULT_CONFIG, help=f"experiment YAML (default: {DEFAULT_CONFIG})")
    start.add_argument("--workers", type=int, default=0,
                       help="workers to start (default: cluster.workers, else one per core)")
    start.add_argument("--run", help="run name (default: the config's)")
    start.add_argument("--router", help="router endpoint (default: the config's cluster.router)")
    start.add_argument("overrides", nargs="*", help="key=value overrides of the config")
    start.set_defaults(func=up)
    more = sub.add_parser("workers", help="start more workers that join a running run")
    more.add_argument("--count", "-n", type=int, default=1)
    more.add_argument("--router", default=None, help="router endpoint (default: that of the run `up` started here, "
                      f"else {DEFAULT_ROUTER})")
    more.add_argument("--run", help="run to join (default: the only one on the router)")
    more.add_argument("--envs", type=int, default=0, help="slots per worker (default: the run's)")
    more.set_defaults(func=workers)
    stop = sub.add_parser("down", help="stop a run's processes (SIGTERM, then SIGKILL)")
    stop.add_argument("--run", help="run to stop (default: the one `up` started last)")
    stop.add_argument("--timeout", type=float, default=30.0, help="seconds to wait after SIGTERM (default: 30)")
    stop.set_defaults(func=down)
    args = p.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
