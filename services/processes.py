"""Starting and stopping service processes, one way for everyone who does it: `make up` and
`make workers` (services/launch.py), `agileflight worker --count N` (services/worker.py),
`agileflight bench cluster` (services/bench_cluster.py) and the integration tests
(tests/procs.py).

A service is a fresh `python -m services.<name>` process (a process that holds a Zenoh
session is never forked) with this process's environment plus unbuffered output and, when
`threads` is given, the compute-thread variables of OpenMP, MKL and OpenBLAS. Nothing here
imports Zenoh or torch, so the launchers stay light.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Iterable, Sequence

ROOT = Path(__file__).resolve().parents[1]  # the checkout that holds services/ and agileflight/
THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def service_env(threads: int | None = None, importable: bool = False, **extra: str) -> dict[str, str]:
    """The environment of a child: this process's, PYTHONUNBUFFERED=1, with `threads` every
    THREAD_VARS set to it, with `importable` the checkout first on PYTHONPATH (`python -m
    services.x` then works from any working directory), and `extra` last."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    if threads:
        env.update({var: str(threads) for var in THREAD_VARS})
    if importable:
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def start_module(module: str, argv: Sequence[str] = (), *, log: str | Path | None = None, append: bool = True,
                 env: dict[str, str] | None = None, cwd: str | Path | None = None,
                 detach: bool = False) -> subprocess.Popen:
    """`python -m MODULE ARGV...`. With `log`: stdin from /dev/null, stdout and stderr to that
    file (appended, or truncated with append=False); without, this process's streams.
    `detach`: in a session of its own, so that it outlives this process and its Ctrl-C."""
    cmd = [sys.executable, "-m", module, *argv]
    if log is None:
        return subprocess.Popen(cmd, env=env, cwd=cwd, start_new_session=detach)
    log = Path(log)
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "ab" if append else "wb") as out:
        return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT, env=env,
                                cwd=cwd, start_new_session=detach)


def stop_processes(procs: Iterable[subprocess.Popen], grace_s: float) -> None:
    """SIGTERM to those still running (a service then closes its session and writes its
    state), at most `grace_s` seconds for all of them to exit, then SIGKILL what is left."""
    procs = list(procs)
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    end = time.monotonic() + grace_s
    for p in procs:
        try:
            p.wait(timeout=max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=10)
