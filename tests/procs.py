"""Real service processes for integration tests: started with one torch thread, logged to
files, waited on with bounded polls, and stopped in teardown whatever happens (SIGTERM,
then SIGKILL). They are started and stopped as `make up` and `agileflight bench cluster`
start and stop them (services/processes.py)."""
from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from services.processes import ROOT, service_env, start_module, stop_processes

CLUSTER_CONFIG = ROOT / "tests" / "configs" / "cluster_tiny.yaml"  # the cluster tests' tiny run
CLUSTER_RUN = "cluster_tiny"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def child_env(**extra: str) -> dict:
    """A test child's environment: one compute thread, the checkout importable, `extra`."""
    return service_env(threads=1, importable=True, **extra)


def cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    """`agileflight ARGS...` to completion (killed after `timeout`)."""
    return subprocess.run([sys.executable, "-m", "agileflight.cli", *args], cwd=ROOT, env=child_env(),
                          capture_output=True, text=True, timeout=timeout)


def wait_for(what: str, fn, logs, timeout: float = 60.0, every: float = 0.5):
    """fn()'s first truthy value, polled for at most `timeout` seconds; else fail the test
    with `what` and the processes' logs (`logs()`)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        out = fn()
        if out:
            return out
        time.sleep(every)
    pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}\n{logs()}")


class Procs:
    """Named `python -m MODULE ...` processes, each logging (stdout and stderr) to logs/<name>.log."""

    def __init__(self, logs: Path) -> None:
        self.logs = logs
        self.logs.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, module: str, *args: str, **env: str) -> subprocess.Popen:
        p = start_module(module, args, log=self.logs / f"{name}.log", env=child_env(**env), cwd=ROOT)
        self.procs[name] = p
        return p

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        """Signal one process (SIGKILL by default) and wait for it."""
        p = self.procs[name]
        p.send_signal(sig)
        p.wait(timeout=20)

    def alive(self, name: str) -> bool:
        return self.procs[name].poll() is None

    def log(self, name: str) -> str:
        f = self.logs / f"{name}.log"
        return f.read_text(errors="replace") if f.exists() else ""

    def tail(self, n: int = 15) -> str:
        return "\n".join(f"--- {name}\n" + "\n".join(self.log(name).splitlines()[-n:]) for name in self.procs)

    def wait(self, what: str, fn, timeout: float = 60.0, every: float = 0.5):
        """fn()'s first truthy value, polled for at most `timeout` seconds; else fail with the logs."""
        return wait_for(what, fn, self.tail, timeout, every)

    def close(self, grace_s: float = 15.0) -> None:
        """SIGTERM to all (the services then close their sessions), SIGKILL to what is left."""
        stop_processes(self.procs.values(), grace_s)
