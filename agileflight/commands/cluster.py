"""`agileflight router|learner|worker|task-manager|status|pull`: the cluster's commands.

Each service runs in its own process with its own Zenoh session (services/); these parsers
only hand their arguments over. `worker --count N` starts N fresh worker processes (a
process that holds a Zenoh session is never forked) and waits for them. See docs/cluster.md.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"


def _router(args) -> int:
    from services import router

    return router.run(args)


def _learner(args) -> int:
    from services import learner

    return learner.run(args)


def _task_manager(args) -> int:
    from services import task_manager

    return task_manager.run(args)


def _local_router(args) -> None:
    """--router defaults to the endpoint of the run `make up` started here, else loopback."""
    if args.router is None:
        from services.common import local_router

        args.router = local_router(args.runs_dir)[0]


def _status(args) -> int:
    from services import status

    _local_router(args)
    return status.run(args)


def _pull(args) -> int:
    from services import pull

    _local_router(args)
    return pull.run(args)


def _worker(args) -> int:
    from services import worker

    if args.count <= 1:
        return worker.run(args)
    # N fresh processes, each with its own session; this one holds none
    if args.router is None:
        from services.common import local_router

        args.router = local_router()[0]
    argv = ["--router", args.router, "--lease-ms", str(args.lease_ms), "--log-level", args.log_level]
    for flag, value in (("--run", args.run), ("--zenoh-config", args.zenoh_config), ("--device", args.device)):
        if value:
            argv += [flag, value]
    if args.envs:
        argv += ["--envs", str(args.envs)]
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", PYTHONUNBUFFERED="1")
    procs = []
    for i in range(args.count):
        extra = ["--id", f"{args.id}-{i}"] if args.id else []
        if args.log_file:
            root, ext = os.path.splitext(args.log_file)
            extra += ["--log-file", f"{root}-{i}{ext or '.log'}"]
        procs.append(subprocess.Popen([sys.executable, "-m", "services.worker", *argv, *extra], env=env))
    print(f"started {args.count} workers (pids {', '.join(str(p.pid) for p in procs)}); Ctrl-C stops them", flush=True)

    def forward(signum, frame):
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, forward)
    signal.signal(signal.SIGINT, forward)
    try:
        while any(p.poll() is None for p in procs):
            time.sleep(0.2)
    finally:
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
    return max((p.returncode or 0) for p in procs) if procs else 0


def _add_query_args(p) -> None:
    p.add_argument("--router", default=None, help="router endpoint (default: that of the run `make up` started "
                   f"here, else {DEFAULT_ROUTER})")
    p.add_argument("--run", help="run name (default: the only run answering, else runs/.current)")
    p.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait for answers (default: 3)")
    p.add_argument("--zenoh-config", default="", help="json5 with more Zenoh settings (TLS, auth): see deploy/")


def register(sub) -> None:
    from services import learner, router, task_manager, worker

    p = sub.add_parser("router", help="run the Zenoh router of a cluster",
                       description="A Zenoh session in router mode (multicast scouting off) that every service connects to.")
    router.add_arguments(p)
    p.set_defaults(func=_router)

    p = sub.add_parser("learner", help="run the learner service",
                       description="Gathers rollouts, drops samples older than cluster.max_policy_lag, updates PPO, "
                       "publishes weights, writes checkpoints, answers status and checkpoint queries. Resumes from "
                       "runs/<run>/checkpoints/latest.pt when it exists.")
    learner.add_arguments(p)
    p.set_defaults(func=_learner)

    p = sub.add_parser("worker", help="run one or more simulation workers",
                       description="Stateless simulation slots: weights from the learner, tracks from the task manager.")
    worker.add_arguments(p)
    p.add_argument("--count", "-n", type=int, default=1, help="worker processes to start (default: 1)")
    p.set_defaults(func=_worker)

    p = sub.add_parser("task-manager", help="run the task-manager service",
                       description="The task set behind Zenoh: slot returns in, switched tracks out; frees the slots "
                       "of workers that disappear. Resumes from runs/<run>/task_manager.json.")
    task_manager.add_arguments(p)
    p.set_defaults(func=_task_manager)

    p = sub.add_parser("status", help="show the status of a running cluster",
                       description="Learner, task manager and workers of a running cluster. Exit 1 when none answers.")
    _add_query_args(p)
    p.add_argument("--watch", action="store_true", help="keep refreshing (Ctrl-C stops)")
    p.add_argument("--interval", type=float, default=2.0, help="seconds between refreshes with --watch")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=_status)

    p = sub.add_parser("pull", help="fetch a checkpoint from a running learner",
                       description="Fetch the latest (default), best or a given version's checkpoint over Zenoh.")
    _add_query_args(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--best", action="store_true", help="the best by the training metric")
    g.add_argument("--version", type=int, help="the checkpoint of this policy version (one of the kept ones)")
    p.add_argument("--out", required=True, help="file to write")
    p.set_defaults(func=_pull)
