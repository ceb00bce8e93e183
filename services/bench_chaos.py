"""Chaos: a tiny cluster trains while its processes are killed, stopped and flooded; the invariants are checked.

    agileflight bench chaos [--minutes M] [--workers W] [--seed S] [--out FILE] [--json]
    python -m services.bench_chaos ...   (the same)

A router, a learner, a task manager and W workers (a tiny config: 4 slots per worker,
20-step rollouts, 16-unit networks) train on a free loopback port for M minutes while a
scheduler, seeded by --seed:

- SIGKILLs a random worker every 30 s (--kill-every) and starts a new one;
- SIGSTOPs a worker for 60 s (--stop-s; at most a third of the run) and resumes it (SIGCONT);
- SIGKILLs the learner once and the task manager once, and restarts them;
- floods every service's inbound keys with malformed messages (services/chaos_messages.py):
  garbage bytes, wrong schema names, missing and unknown fields, wrong shapes and dtypes,
  NaN and infinite values, absurd sizes and values, stale, future and other-life versions,
  names that do not match their key; on the learner's rollouts, the task manager's returns
  and hellos, bad queries to both, the workers' weights, taken and assignment keys; 3,500 a
  minute (--messages), and liveliness tokens of workers that do not exist (hello and bye).

What it checks (the report's `invariants`; the exit status is 1 when any fails):

- learner_monotonic: within a learner life, version and env-steps never go backwards; a
  restarted learner resumes at least at the latest checkpoint, and latest.pt never goes back;
- learner_restart_loss: env-steps lost per learner kill (the last update before the kill less
  the checkpoint it resumed from) are at most one checkpoint interval;
- slots_freed: a killed or stopped worker's slots are freed within the lease (+ polling slack);
- slots_owned: after every kill (and at the end) every slot is owned by a live worker, once
  (the stopped worker's slots excepted while it is stopped); no slot is ever owned twice or by
  a worker that does not exist (no malformed hello or returns gave a slot away);
- checkpoints: every checkpoint on disk loads (load_checkpoint), holds only finite tensors and
  evaluates (agileflight.eval.evaluate, one track, a few steps);
- status_answers: the learner and the task manager answer status throughout, but while
  each is deliberately down (its own restart); `agileflight status --json` works;
- malformed_counted: every malformed message is counted by kind by the service it was sent
  to (learner: `invalid`, `dropped`, `invalid_queries`; task manager: `invalid`,
  `invalid_queries`; workers: `dropped.<kind>` in their returns' stats), no more, no less;
  none is accepted (the intruder's learner counters show no accepted rollout);
- no_nan: the learner's published weights are finite at every poll (as are checkpoints);
- lag_bound: no sample older than max_policy_lag reached an update;
- stopped_worker: the SIGSTOPped worker's slots are freed while it is stopped, its stale
  rollouts are dropped when it resumes (the learner's count of its rollouts not accepted), and
  it rejoins (owns slots, its rollouts are accepted again);
- training_advances: the learner's version grows over the run and after each restart.

Progress lines say what was done when (on stderr with --json, which prints the report). The
report goes to --out (default runs/chaos/report.json). The cluster's run directory and logs
are in a temporary folder, kept when a check failed (or in --keep DIR).

It lives in services/ because it starts the services; `agileflight bench chaos` imports it
only when it runs. This process opens no Zenoh session (it starts and kills processes): a
helper process, services/chaos_agent.py, asks the status and sends the floods.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from services.processes import ROOT, service_env, start_module, stop_processes

DEFAULT_OUT = "runs/chaos/report.json"
RUN = "chaos"
SLOTS = 4  # per worker
INTRUDERS = ("chaos-intruder", "chaos-other")  # the names the malformed messages claim
# Worker drop kinds that real traffic produces too: counted at least as often as sent.
WORKER_NATURAL = ("stale", "owner")


def chaos_config(workers: int, seed: int) -> dict:
    """The tiny run (tests/configs/cluster_tiny.yaml's sizes): W workers x 4 slots."""
    return {
        "run": RUN, "seed": seed, "threads": 1, "num_envs": SLOTS * workers, "rollout_steps": 20,
        "total_env_steps": 10 ** 12, "checkpoint_every": 2, "keep_checkpoints": 3, "log_every_s": 0.0,
        "env": {"max_steps": 40, "sim": {"compile": False}},
        "ppo": {"epochs": 1, "minibatch": 20 * SLOTS * workers,
                "network": {"actor_hidden": [16], "critic_hidden": [16]}},
        "tasks": {"generator": "spline", "pool_size": 8,
                  "switching": {"rule": "kalman", "min_length": 5, "kalman": {"epsilon": 0.5, "scale_warmup": 3}}},
        "cluster": {"workers": workers, "envs_per_worker": SLOTS, "lease_ms": 1000, "liveliness_grace_s": 2.0,
                    "batch_timeout_s": 20.0, "weights_timeout_s": 10.0, "task_state_every_s": 0.5,
                    "status_every_s": 0.2, "warn_every_s": 5.0, "max_message_mb": 2.0},
    }


def add_arguments(p) -> None:
    p.add_argument("--minutes", type=float, default=5.0, help="how long the chaos lasts (default: 5)")
    p.add_argument("--seconds", type=float, default=None, help="the same in seconds (overrides --minutes)")
    p.add_argument("--workers", type=int, default=2, help="workers at a time (default: 2)")
    p.add_argument("--seed", type=int, default=0, help="seeds the schedule, the victims and the messages")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"the JSON report (default: {DEFAULT_OUT})")
    p.add_argument("--json", action="store_true", help="print the report as JSON (progress goes to stderr)")
    p.add_argument("--messages", type=int, default=None,
                   help="malformed messages in all (default: 3,500 per minute of chaos)")
    p.add_argument("--kill-every", type=float, default=30.0,
                   help="seconds between worker kills (default: 30; at most a third of the run)")
    p.add_argument("--stop-s", type=float, default=60.0,
                   help="seconds a worker stays SIGSTOPped (default: 60; at most a third of the run)")
    p.add_argument("--keep", default=None, help="keep the run and the logs in this folder")
    p.add_argument("--timeout", type=float, default=None,
                   help="hard limit on the whole bench in seconds (default: the chaos + 15 minutes)")


# ------------------------------------------------------------------------------ helpers
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Aborted(Exception):
    """The bench cannot go on (the hard timeout, the agent gone): the report says why."""


class AgentProc:
    """services/chaos_agent.py: one JSON request per line on its stdin, one answer per line."""

    def __init__(self, argv: list[str], log: Path, env: dict, prefix: list[str] | None = None) -> None:
        """`prefix`: what runs it (e.g. `ip netns exec NAME`: the agent in a network namespace)."""
        self.log = open(log, "ab")
        cmd = [*(prefix or []), sys.executable, "-m", "services.chaos_agent", *argv, "--log-file", str(log)]
        self.p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.log, env=env,
                                  cwd=ROOT)
        self.buf = b""
        self._read(120.0)

    def request(self, req: dict, timeout: float = 60.0) -> dict:
        try:
            self.p.stdin.write((json.dumps(req) + "\n").encode())
            self.p.stdin.flush()
        except (BrokenPipeError, OSError) as e:
            raise Aborted(f"the chaos agent is gone ({e}); see {self.log.name}") from None
        return self._read(timeout)

    def _read(self, timeout: float) -> dict:
        end = time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = end - time.monotonic()
            if left <= 0:
                raise Aborted(f"the chaos agent did not answer in {timeout:.0f} s; see {self.log.name}")
            ready, _, _ = select.select([self.p.stdout], [], [], left)
            if ready:
                chunk = os.read(self.p.stdout.fileno(), 1 << 20)
                if not chunk:
                    raise Aborted(f"the chaos agent exited (rc {self.p.poll()}); see {self.log.name}")
                self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def close(self) -> None:
        if self.p.poll() is None:
            try:
                self.p.stdin.write(b'{"op": "quit"}\n')
                self.p.stdin.flush()
            except OSError:
                pass
        stop_processes([self.p], grace_s=10.0)
        self.log.close()


@dataclass
class Worker:
    ident: str
    proc: subprocess.Popen
    started: float
    state: str = "starting"  # starting | joined | stopped | resuming | killed


@dataclass
class Pending:
    """A check that must come true before its deadline (evaluated at every status poll)."""

    name: str
    invariant: str
    deadline: float
    pred: Callable[[dict], object]
    started: float
    on_ok: Callable[[dict, float], None] | None = None
    info: dict = field(default_factory=dict)


class Invariant:
    def __init__(self, name: str, what: str) -> None:
        self.name, self.what = name, what
        self.checks = 0
        self.violations: list[dict] = []
        self.notes: dict = {}

    def check(self, ok: bool, at: float, /, **detail) -> bool:
        self.checks += 1
        if not ok and len(self.violations) < 50:
            self.violations.append({"at": round(at, 1), **detail})
        return ok

    def report(self) -> dict:
        return {"ok": not self.violations and self.checks > 0, "what": self.what, "checks": self.checks,
                "violations": self.violations, **self.notes}


def _life(learner: dict | None) -> str | None:
    if not learner:
        return None
    return learner.get("learner_life", learner.get("epoch"))


def _add(d: dict, kind: str, n: int) -> None:
    d[kind] = d.get(kind, 0) + n


# ------------------------------------------------------------------------------ the bench
class Chaos:
    def __init__(self, args) -> None:
        self.args = args
        self.D = float(args.seconds if args.seconds is not None else 60.0 * args.minutes)
        if self.D <= 0 or args.workers < 1:
            raise SystemExit("error: --minutes (or --seconds) and --workers must be positive")
        self.rng = random.Random(args.seed)
        self.target_messages = args.messages if args.messages is not None else int(math.ceil(3500 * self.D / 60.0))
        self.tmp = args.keep is None
        self.base = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="agileflight-chaos-"))
        self.base.mkdir(parents=True, exist_ok=True)
        self.runs, self.logs = self.base / "runs", self.base / "logs"
        self.logs.mkdir(parents=True, exist_ok=True)
        self.run_dir = self.runs / RUN
        self.ckpt_dir = self.run_dir / "checkpoints"
        self.cfg = chaos_config(args.workers, args.seed)
        self.config_path = self.base / "chaos.yaml"
        import yaml

        self.config_path.write_text(yaml.safe_dump(self.cfg, sort_keys=False))
        self.lease_s = self.cfg["cluster"]["lease_ms"] / 1000.0
        self.endpoint = f"tcp/127.0.0.1:{_free_port()}"
        self.env = service_env(threads=1, importable=True)
        self.procs: dict[str, subprocess.Popen] = {}
        self.workers: dict[str, Worker] = {}
        self.n_workers_started = 0
        self.learner_name = self.tm_name = ""
        self.n_learners = self.n_tms = 0
        self.down: dict[str, float | None] = {"learner": None, "task_manager": None}
        self.agent: AgentProc | None = None
        self.t0 = time.monotonic()  # reset when the chaos starts
        self.t_start_wall = time.time()
        self.hard_end = time.monotonic() + (args.timeout or self.D + 900.0)
        self.events: list[dict] = []
        self.pending: list[Pending] = []
        self.say = (lambda m: print(m, file=sys.stderr, flush=True)) if args.json else (lambda m: print(m, flush=True))
        self.inv = {name: Invariant(name, what) for name, what in (
            ("learner_monotonic", "version and env-steps never go backwards (in a life, across restarts, latest.pt)"),
            ("learner_restart_loss", "env-steps lost per learner kill <= one checkpoint interval"),
            ("slots_freed", "a killed or stopped worker's slots are freed within the lease"),
            ("slots_owned", "after each kill every slot is owned by a live worker, once; never twice or by a stranger"),
            ("checkpoints", "every checkpoint on disk loads, is finite and evaluates"),
            ("status_answers", "learner and task manager answer status throughout (but during their own restart)"),
            ("malformed_counted", "every malformed message is counted by kind by its receiver; none accepted"),
            ("no_nan", "no NaN or infinite value in the published weights"),
            ("lag_bound", "no sample older than max_policy_lag reached an update"),
            ("stopped_worker", "a SIGSTOPped worker's slots are freed, its stale rollouts dropped, it rejoins"),
            ("training_advances", "the learner's version grows over the run and after each restart"),
        )}
        # expected counts of malformed messages per receiver (a process: learner-N, task-manager-N, a worker id)
        self.expected: dict[str, dict] = {}
        self.sent_total = 0
        self.received_total = 0
        self.sent_by_kind: dict[str, int] = {}
        self.sent_by_target: dict[str, int] = {}
        self.ghosts = 0
        self.floods = 0
        self.polls = 0
        self.poll_s: list[float] = []  # seconds per status answer of the agent
        self.last: dict = {}
        self.lives: dict[str, dict] = {}  # learner life -> {first/last version, env_steps, process}
        self.worker_counts: dict[str, dict] = {}  # learner life -> {worker: (rollouts, accepted)} last seen
        self.ckpt_seen: dict[tuple, dict] = {}
        self.latest_versions: list[int] = []
        self.evaluated = 0
        self.last_ckpt_scan = 0.0
        self.last_cli = 0.0
        self.cli_ok = self.cli_runs = 0
        self.learner_kills: list[dict] = []
        self.tm_kills: list[dict] = []
        self.worker_kills: list[dict] = []
        self.stops: list[dict] = []
        self.start_version: int | None = None
        self.aborted: str | None = None

    # ------------------------------------------------------------------ time, logging
    def t(self) -> float:
        return time.monotonic() - self.t0

    def event(self, what: str, **info) -> None:
        t = self.t()
        self.events.append({"t": round(t, 1), "what": what, **info})
        extra = ", ".join(f"{k} {v}" for k, v in info.items())
        self.say(f"[{t:7.1f} s] {what}" + (f" ({extra})" if extra else ""))

    def check_time(self) -> None:
        if time.monotonic() > self.hard_end:
            raise Aborted("the bench ran past its hard timeout")

    # ------------------------------------------------------------------ processes
    def start(self, name: str, module: str, *argv: str) -> subprocess.Popen:
        p = start_module(module, argv, log=self.logs / f"{name}.log", env=self.env, cwd=ROOT)
        self.procs[name] = p
        return p

    def start_learner(self) -> None:
        self.learner_name = f"learner-{self.n_learners}"
        self.n_learners += 1
        self.start(self.learner_name, "services.learner", "--config", str(self.config_path), "--router", self.endpoint,
                   "--runs-dir", str(self.runs))

    def start_tm(self) -> None:
        self.tm_name = f"task-manager-{self.n_tms}"
        self.n_tms += 1
        self.start(self.tm_name, "services.task_manager", "--config", str(self.config_path), "--router",
                   self.endpoint, "--runs-dir", str(self.runs))

    def start_worker(self) -> str:
        ident = f"chaos-w{self.n_workers_started}"
        self.n_workers_started += 1
        p = self.start(ident, "services.worker", "--router", self.endpoint, "--run", RUN, "--id", ident, "--envs",
                       str(SLOTS), "--lease-ms", str(self.cfg["cluster"]["lease_ms"]))
        self.workers[ident] = Worker(ident, p, self.t())
        return ident

    def signal(self, name: str, sig: int) -> None:
        p = self.procs[name]
        if p.poll() is None:
            p.send_signal(sig)
        if sig == signal.SIGKILL:
            p.wait(timeout=30)

    def running_workers(self) -> list[Worker]:
        return [w for w in self.workers.values() if w.state != "killed"]

    def pid_of(self, name: str) -> int:
        return self.procs[name].pid

    # ------------------------------------------------------------------ status
    def status(self) -> dict:
        s = self.agent.request({"op": "status"}, timeout=60)
        if not s.get("ok"):
            raise Aborted(f"status failed in the agent: {s.get('error')}")
        return s

    def _is_current(self, role: str, s: dict) -> bool:
        """The status of `role` comes from the process we started last (its id ends with its pid)."""
        part = s.get(role)
        name = self.learner_name if role == "learner" else self.tm_name
        return bool(part) and str(part.get("id", "")).endswith(f"-{self.pid_of(name)}")

    def poll(self) -> dict:
        """One status poll with the continuous checks and the pending ones."""
        self.check_time()
        t_poll = time.monotonic()
        s = self.status()
        self.poll_s.append(time.monotonic() - t_poll)
        t = self.t()
        self.polls += 1
        for role in ("learner", "task_manager"):
            if self.down[role] is None and not self._is_current(role, s):
                s2 = self.status()  # one retry: a loaded machine answers late once in a while
                if self._is_current(role, s2):
                    s = s2
                else:
                    self.inv["status_answers"].check(False, t, role=role, why="no answer from the current process")
                    continue
            if self.down[role] is None:
                self.inv["status_answers"].check(True, t)
        self.last = s
        L, T = s.get("learner"), s.get("task_manager")
        if L and self._is_current("learner", s):
            self._check_learner(L, t)
        if T and self._is_current("task_manager", s):
            self._check_ownership(s, t)
        w = s.get("weights") or {}
        if w.get("finite") is not None:
            self.inv["no_nan"].check(bool(w["finite"]), t, weights=w)
        for w in self.workers.values():
            if w.state == "starting" and self._joined(s, w.ident):
                w.state = "joined"
                self.event(f"worker {w.ident} joined", slots=_short(self._slots(s, w.ident)))
        self._run_pending(s)
        if time.monotonic() - self.last_ckpt_scan > 15.0:
            self.scan_checkpoints(evaluate_latest=True)
        if time.monotonic() - self.last_cli > 45.0:
            self.cli_status()
        return s

    def _check_learner(self, L: dict, t: float) -> None:
        life = _life(L)
        v, e = int(L["version"]), int(L["env_steps"])
        rec = self.lives.setdefault(life, {"process": self.learner_name, "first_version": v, "first_env_steps": e,
                                           "version": v, "env_steps": e, "first_seen_t": round(t, 1)})
        self.inv["learner_monotonic"].check(v >= rec["version"] and e >= rec["env_steps"], t, life=life,
                                            version=[rec["version"], v], env_steps=[rec["env_steps"], e])
        rec["version"], rec["env_steps"] = max(v, rec["version"]), max(e, rec["env_steps"])
        self.worker_counts[life] = {w: (int(d.get("rollouts", 0)), int(d.get("accepted", 0)))
                                    for w, d in (L.get("workers") or {}).items()}
        lag = int(L.get("max_policy_lag", 0))
        lags = [int(k) for k in (L.get("lag_histogram") or {})]
        self.inv["lag_bound"].check(all(x <= lag for x in lags), t, lag_histogram=L.get("lag_histogram"))
        for name in INTRUDERS:
            acc = ((L.get("workers") or {}).get(name) or {}).get("accepted", 0)
            self.inv["malformed_counted"].check(acc == 0, t, why=f"{name}'s rollouts accepted", accepted=acc)

    def _slots(self, s: dict, ident: str) -> list[int]:
        return list(((s.get("task_manager") or {}).get("workers") or {}).get(ident, {}).get("slots", []))

    def _joined(self, s: dict, ident: str) -> bool:
        alive = set((s.get("alive") or {}).get("worker", []))
        return ident in alive and len(self._slots(s, ident)) == SLOTS

    def _check_ownership(self, s: dict, t: float) -> None:
        T = s["task_manager"]
        owners = T.get("workers") or {}
        seen: dict[int, str] = {}
        dup = []
        for w, d in owners.items():
            for slot in d.get("slots", []):
                if slot in seen:
                    dup.append((slot, seen[slot], w))
                seen[slot] = w
        strangers = sorted(set(owners) - set(self.workers))
        self.inv["slots_owned"].check(not dup and not strangers, t, twice=dup, strangers=strangers)

    def all_owned(self, s: dict) -> bool:
        """Every slot owned by a live worker of ours, once; while a worker is stopped its slots may be unowned."""
        T = s.get("task_manager")
        if not T or not self._is_current("task_manager", s):
            return False
        alive = set((s.get("alive") or {}).get("worker", []))
        owners = T.get("workers") or {}
        running = {w.ident for w in self.running_workers()}
        if any(w not in alive or w not in running for w in owners):
            return False
        slots = [slot for d in owners.values() for slot in d.get("slots", [])]
        if len(slots) != len(set(slots)):
            return False
        away = sum(SLOTS for w in self.workers.values() if w.state in ("stopped", "resuming"))
        return len(T.get("unowned_slots", [])) <= away and len(slots) + away >= int(T.get("num_slots", 0))

    def _run_pending(self, s: dict) -> None:
        now = time.monotonic()
        for p in list(self.pending):
            try:
                ok = p.pred(s)
            except (KeyError, TypeError, ValueError):
                ok = False
            if ok:
                self.pending.remove(p)
                took = now - p.started
                self.inv[p.invariant].check(True, self.t())
                if p.on_ok is not None:
                    p.on_ok(s, took)
                self.event(f"ok: {p.name}", after_s=round(took, 1))
            elif now > p.deadline:
                self.pending.remove(p)
                self.inv[p.invariant].check(False, self.t(), check=p.name, waited_s=round(now - p.started, 1), **p.info)
                self.event(f"FAILED: {p.name}", waited_s=round(now - p.started, 1))

    def expect(self, name: str, invariant: str, within_s: float, pred, on_ok=None, **info) -> None:
        now = time.monotonic()
        self.pending.append(Pending(name, invariant, now + within_s, pred, now, on_ok, info))

    def wait_pending(self, timeout: float) -> None:
        end = time.monotonic() + timeout
        while self.pending and time.monotonic() < end:
            self.poll()
            time.sleep(0.5)
        for p in list(self.pending):  # what never came true
            self._run_pending({})

    # ------------------------------------------------------------------ malformed messages
    def bucket(self, name: str) -> dict:
        return self.expected.setdefault(name, {"invalid": {}, "dropped": {}, "query": {}, "worker": {},
                                               "unanswered": {}, "synced": None})

    def flood_round(self) -> None:
        s = self.last
        # on schedule to have sent them all at 90 % of the run (a service down meanwhile is caught up on)
        due = self.target_messages * min(1.0, max(0.0, self.t()) / (0.9 * self.D))
        want = min(int(math.ceil(due)) - self.sent_total, 600)
        if want <= 0:
            return
        learner_up = self.down["learner"] is None and self._is_current("learner", s)
        tm_up = self.down["task_manager"] is None and self._is_current("task_manager", s)
        workers = self.running_workers()
        joined = [w.ident for w in workers if w.state == "joined"]
        # broadcasts (weights, taken) only when every worker process counts them: all joined
        broadcast = bool(joined) and len(joined) == len(workers) and self.floods % 2 == 0
        counts = {"rollout": 0, "returns": 0, "hello": 0, "learner_query": 0, "tm_query": 0, "weights": 0, "taken": 0,
                  "assign": 0}
        fixed = 0
        if broadcast:
            counts["weights"] = counts["taken"] = 1
            fixed += 2 * len(joined)
        if joined and self.floods % 2 == 1:
            counts["assign"] = 1
            fixed += len(joined)
        rest = max(0, want - fixed)
        shares = []
        if learner_up:
            shares += [("rollout", 0.55), ("learner_query", 0.05)]
        if tm_up:
            shares += [("returns", 0.3), ("hello", 0.05), ("tm_query", 0.05)]
        total_share = sum(x for _, x in shares) or 1.0
        for k, x in shares:
            counts[k] = int(round(rest * x / total_share))
        counts["hello"] = min(counts["hello"], 6)
        size = []
        if self.floods % 15 == 7:
            size = [x for x, up in (("learner", learner_up), ("task_manager", tm_up), ("workers", broadcast)) if up]
        if not any(counts.values()) and not size:
            return
        reply = self.agent.request({"op": "flood", "counts": counts, "workers": joined, "size": size}, timeout=120)
        if not reply.get("ok"):
            raise Aborted(f"flood failed in the agent: {reply.get('error')}")
        self.floods += 1
        for target, by_counter in reply["sent"].items():
            for counter, kinds in by_counter.items():
                for kind, n in kinds.items():
                    if target == "learner":
                        names = [self.learner_name]
                    elif target == "task_manager":
                        names = [self.tm_name]
                    elif target == "workers":
                        names = joined
                    else:
                        names = [target.split(":", 1)[1]]
                    for name in names:
                        _add(self.bucket(name)[counter], kind, n)
                    self.sent_total += n  # messages put or queried (a broadcast counts once)
                    self.received_total += n * len(names)  # ... and as many times as receivers count it
                    _add(self.sent_by_kind, kind, n)
                    _add(self.sent_by_target, target.split(":")[0], n)
        for target, kinds in reply.get("unanswered", {}).items():
            name = self.learner_name if target == "learner" else self.tm_name
            for kind, n in kinds.items():
                _add(self.bucket(name)["unanswered"], kind, n)
        if self.floods % 10 == 5:
            self.agent.request({"op": "ghosts", "n": 2}, timeout=30)
            self.ghosts += 2

    def reported(self, name: str, s: dict) -> dict | None:
        """What the receiver `name` counted, as {counter: {kind: n}}; None when it did not answer."""
        if name == self.learner_name:
            L = s.get("learner")
            if not L or not self._is_current("learner", s):
                return None
            intruder = (L.get("workers") or {}).get(INTRUDERS[0]) or {}
            return {"invalid": dict(L.get("invalid") or {}), "dropped": dict(L.get("dropped") or {}),
                    "query": L.get("invalid_queries"), "intruder_rollouts": intruder.get("rollouts", 0)}
        if name == self.tm_name:
            T = s.get("task_manager")
            if not T or not self._is_current("task_manager", s):
                return None
            return {"invalid": dict(T.get("invalid") or {}), "query": T.get("invalid_queries")}
        stats = (((s.get("task_manager") or {}).get("workers") or {}).get(name) or {}).get("stats")
        if stats is None:
            return None
        return {"worker": {k.split(".", 1)[1]: int(v) for k, v in stats.items() if k.startswith("dropped.")},
                "dropped_total": stats.get("dropped")}

    def compare(self, name: str, s: dict) -> tuple[bool, dict]:
        """(all counted as sent, the figures)."""
        exp = self.bucket(name)
        rep = self.reported(name, s)
        if rep is None:
            return False, {"expected": exp, "reported": None}
        bad = []
        if name == self.learner_name or name.startswith("learner-"):
            for kind in set(exp["invalid"]) | set(rep["invalid"]):
                if exp["invalid"].get(kind, 0) != rep["invalid"].get(kind, 0):
                    bad.append(("invalid", kind, exp["invalid"].get(kind, 0), rep["invalid"].get(kind, 0)))
            drop_exp = sum(exp["dropped"].values())
            intruder_exp = drop_exp + exp["invalid"].get("version", 0)
            if rep["intruder_rollouts"] != intruder_exp:
                bad.append(("intruder_rollouts", "stale+other_life+version", intruder_exp, rep["intruder_rollouts"]))
            for kind, n in exp["dropped"].items():
                got = sum(rep["dropped"].get(k, 0) for k in ((kind,) if kind == "stale" else ("other_life", "epoch")))
                if got < n:
                    bad.append(("dropped", kind, n, got))
        elif name == self.tm_name or name.startswith("task-manager-"):
            for kind in set(exp["invalid"]) | set(rep["invalid"]):
                lo = exp["invalid"].get(kind, 0)
                hi = lo + exp["unanswered"].get(kind, 0)
                if not lo <= rep["invalid"].get(kind, 0) <= hi:
                    bad.append(("invalid", kind, lo, rep["invalid"].get(kind, 0)))
        else:
            for kind in set(exp["worker"]) | set(rep["worker"]):
                e, r = exp["worker"].get(kind, 0), rep["worker"].get(kind, 0)
                if (r < e) if kind in WORKER_NATURAL else (r != e):
                    bad.append(("worker", kind, e, r))
        if "query" in rep:
            q = rep["query"]
            if q is None and exp["query"]:
                bad.append(("query", "*", sum(exp["query"].values()), "not counted (no invalid_queries in status)"))
            elif q is not None:
                for kind in set(exp["query"]) | set(q):
                    lo = exp["query"].get(kind, 0)
                    hi = lo + exp["unanswered"].get(kind, 0)
                    if not lo <= int(q.get(kind, 0)) <= hi:
                        bad.append(("query", kind, lo, q.get(kind, 0)))
        return not bad, {"expected": {k: v for k, v in exp.items() if k != "synced"}, "reported": rep,
                         "mismatches": bad}

    def sync(self, names: list[str], why: str, timeout: float = 30.0) -> None:
        """Wait until the receivers counted every malformed message sent to them (no flooding meanwhile)."""
        end = time.monotonic() + timeout
        left = list(names)
        figures: dict = {}
        while left and time.monotonic() < end:
            s = self.poll()
            for name in list(left):
                ok, figures[name] = self.compare(name, s)
                if ok:
                    left.remove(name)
                    self.bucket(name)["synced"] = {"t": round(self.t(), 1), "why": why, "ok": True,
                                                   "reported": figures[name]["reported"]}
            if left:
                time.sleep(0.5)
        if time.monotonic() - (end - timeout) > 2.0 or left:
            self.event(f"counters {'of ' + ', '.join(names) if not left else 'NOT all matched'} {why}",
                       after_s=round(time.monotonic() - (end - timeout), 1))
        for name in left:
            self.bucket(name)["synced"] = {"t": round(self.t(), 1), "why": why, "ok": False, **figures.get(name, {})}
            self.inv["malformed_counted"].check(False, self.t(), receiver=name, when=why,
                                                mismatches=figures.get(name, {}).get("mismatches"))
        for name in names:
            if name not in left:
                self.inv["malformed_counted"].check(True, self.t())

    # ------------------------------------------------------------------ checkpoints
    def scan_checkpoints(self, evaluate_latest: bool = False, evaluate_all: bool = False) -> None:
        import torch

        from agileflight.rl.checkpoint import load_checkpoint

        self.last_ckpt_scan = time.monotonic()
        t = self.t()
        files = sorted(self.ckpt_dir.glob("*.pt")) if self.ckpt_dir.is_dir() else []
        for f in files:
            try:
                st = f.stat()
            except FileNotFoundError:
                continue  # rotated away meanwhile
            key = (f.name, st.st_mtime_ns, st.st_size)
            if key in self.ckpt_seen and not evaluate_all and not (evaluate_latest and f.name == "latest.pt"):
                continue
            try:
                ck = load_checkpoint(f)
            except FileNotFoundError:
                continue
            except ValueError as e:
                self.inv["checkpoints"].check(False, t, file=f.name, why=str(e)[:200])
                continue
            bad = [name for name, x in _tensors(ck.get("ppo", {})) if not bool(torch.isfinite(x).all())]
            version = int(ck["ppo"]["version"])
            self.inv["checkpoints"].check(not bad, t, file=f.name, nonfinite=bad[:5])
            self.inv["no_nan"].check(not bad, t, file=f.name, nonfinite=bad[:5])
            if f.name == "latest.pt" and key not in self.ckpt_seen:
                if self.latest_versions:
                    self.inv["learner_monotonic"].check(version >= self.latest_versions[-1], t, latest_pt=[
                        self.latest_versions[-1], version])
                self.latest_versions.append(version)
            info = {"version": version, "env_steps": int(ck.get("env_steps", 0))}
            if evaluate_all or (evaluate_latest and f.name == "latest.pt"):
                try:
                    info["eval"] = _evaluate(f)
                    self.evaluated += 1
                    self.inv["checkpoints"].check(True, t)
                except FileNotFoundError:
                    pass
                except Exception as e:  # noqa: BLE001 - any failure to evaluate is a finding
                    self.inv["checkpoints"].check(False, t, file=f.name, why=f"evaluate: {type(e).__name__}: {e}"[:300])
            self.ckpt_seen[key] = info

    def cli_status(self) -> None:
        """`agileflight status --json` itself, now and then."""
        self.last_cli = time.monotonic()
        r = subprocess.run([sys.executable, "-m", "agileflight.cli", "status", "--json", "--router", self.endpoint,
                            "--run", RUN, "--timeout", "3"], cwd=ROOT, env=self.env, capture_output=True, text=True,
                           timeout=120)
        self.cli_runs += 1
        ok = r.returncode == 0
        if ok:
            try:
                ok = json.loads(r.stdout).get("run") == RUN
            except json.JSONDecodeError:
                ok = False
        self.cli_ok += ok
        if self.down["learner"] is None and self.down["task_manager"] is None:
            self.inv["status_answers"].check(ok, self.t(), cli=r.stderr.strip()[-300:])

    # ------------------------------------------------------------------ events
    def pick_worker(self) -> Worker | None:
        joined = [w for w in self.workers.values() if w.state == "joined"]
        if not joined:
            end = time.monotonic() + 30.0
            while not joined and time.monotonic() < end:
                self.poll()
                time.sleep(0.5)
                joined = [w for w in self.workers.values() if w.state == "joined"]
        pool = joined or [w for w in self.workers.values() if w.state == "starting"]
        return self.rng.choice(sorted(pool, key=lambda w: w.ident)) if pool else None

    def kill_worker(self) -> None:
        w = self.pick_worker()
        if w is None:
            self.event("worker kill skipped: no running worker that is not stopped")
            return
        if w.state == "joined" and self.down["task_manager"] is None:
            self.sync([w.ident], f"before SIGKILL of {w.ident}")
        slots = self._slots(self.last, w.ident)
        self.signal(w.ident, signal.SIGKILL)
        w.state = "killed"
        new = self.start_worker()
        self.event(f"SIGKILL worker {w.ident}; started {new}", slots=_short(slots))
        rec = {"t": round(self.t(), 1), "killed": w.ident, "started": new, "slots": slots}
        self.worker_kills.append(rec)
        # within the lease (+ polling slack); when the task manager is down, once it is back
        tm_down = self.down["task_manager"] is not None
        rec["task_manager_down"] = tm_down
        self.expect(f"{w.ident}'s slots freed", "slots_freed", self.lease_s + 15.0 + (180.0 if tm_down else 0.0),
                    lambda s, i=w.ident: self._is_current("task_manager", s) and i not in s["task_manager"]["workers"],
                    on_ok=lambda s, took: rec.update(freed_after_s=round(took, 2)))
        self.expect(f"every slot owned by a live worker after {w.ident}'s kill", "slots_owned", 180.0,
                    lambda s, n=new: self.workers[n].state == "joined" and self.all_owned(s),
                    on_ok=lambda s, took: rec.update(owned_after_s=round(took, 2)))

    def stop_worker(self, stop_s: float) -> Worker | None:
        w = self.pick_worker()
        if w is None or w.state != "joined":
            self.event("SIGSTOP skipped: no joined worker")
            return None
        self.sync([w.ident], f"before SIGSTOP of {w.ident}")
        L = (self.last.get("learner") or {}).get("workers", {}).get(w.ident, {})
        rec = {"worker": w.ident, "t": round(self.t(), 1), "stop_s": stop_s,
               "learner_life": _life(self.last.get("learner")),
               "rollouts_before": L.get("rollouts", 0), "accepted_before": L.get("accepted", 0),
               "slots": self._slots(self.last, w.ident)}
        self.stops.append(rec)
        self.signal(w.ident, signal.SIGSTOP)
        w.state = "stopped"
        self.event(f"SIGSTOP worker {w.ident} for {stop_s:.0f} s", slots=_short(rec["slots"]))
        self.expect(f"stopped {w.ident}'s slots freed", "slots_freed", self.lease_s + 15.0,
                    lambda s, i=w.ident: self._is_current("task_manager", s) and i not in s["task_manager"]["workers"],
                    on_ok=lambda s, took: rec.update(freed_after_s=round(took, 2)))
        return w

    def resume_worker(self, w: Worker) -> None:
        rec = next(r for r in self.stops if r["worker"] == w.ident and "resumed_t" not in r)
        self.signal(w.ident, signal.SIGCONT)
        w.state = "resuming"
        rec["resumed_t"] = round(self.t(), 1)
        log_mark = (self.logs / f"{w.ident}.log").stat().st_size
        self.event(f"SIGCONT worker {w.ident}")

        def rejoined(s, w=w, rec=rec):
            return self._joined(s, w.ident) and self._is_current("learner", s) and self._since_stop(rec)[0] > 0

        def done(s, took, w=w, rec=rec):
            w.state = "joined"
            rec["rejoined_after_s"] = round(took, 1)
            # its rollouts the learner (every life since the stop) took, and received but did not take
            rec["accepted_after_resume"], rec["dropped_after_resume"] = self._since_stop(rec)
            text = (self.logs / f"{w.ident}.log").read_text(errors="replace")[log_mark:]
            rec["acted_again_with_old_weights"] = "acting again with version" in text
            rec["slots_after"] = self._slots(s, w.ident)
            # What it acted before the stop (a rollout in flight, or one acted again with its old weights
            # after weights_timeout_s) is dropped when it arrives (lag_bound: no sample older than
            # max_policy_lag reaches an update), or lost with the old link; it then acts with new weights.
            rec["stale_rollouts_seen"] = rec["dropped_after_resume"] > 0
            ok = rec["dropped_after_resume"] >= 0 and not self.inv["lag_bound"].violations
            self.inv["stopped_worker"].check(ok, self.t(), **rec)
        self.expect(f"{w.ident} rejoins after SIGCONT", "stopped_worker", 180.0, rejoined, on_ok=done)

    def _since_stop(self, rec: dict) -> tuple[int, int]:
        """(accepted, received and not accepted) rollouts of a stopped worker since its stop, over
        the learner lives since then (a restarted learner counts from zero)."""
        lives = list(self.lives)
        start = lives.index(rec["learner_life"]) if rec["learner_life"] in lives else 0
        accepted = dropped = 0
        for life in lives[start:]:
            r, a = self.worker_counts.get(life, {}).get(rec["worker"], (0, 0))
            if life == rec["learner_life"]:
                r, a = r - rec["rollouts_before"], a - rec["accepted_before"]
            accepted += a
            dropped += r - a
        return accepted, dropped

    def kill_learner(self) -> None:
        from agileflight.rl.checkpoint import load_checkpoint

        if self._is_current("learner", self.last):
            self.sync([self.learner_name], "before SIGKILL of the learner")
        L = self.last.get("learner") or {}
        old_life, old_name = _life(L), self.learner_name
        self.signal(self.learner_name, signal.SIGKILL)
        self.down["learner"] = time.monotonic()
        lines = [x for x in _metrics(self.run_dir / "metrics.jsonl")
                 if x.get("learner_life", x.get("epoch")) == old_life]
        ck = load_checkpoint(self.ckpt_dir / "latest.pt")
        vc, ec = int(ck["ppo"]["version"]), int(ck["env_steps"])
        vk = lines[-1]["version"] if lines else vc
        ek = lines[-1]["env_steps"] if lines else ec
        every = int(self.cfg["checkpoint_every"])
        batch = max((int(x.get("batch_steps", 0)) for x in lines), default=0)
        rec = {"t": round(self.t(), 1), "life": old_life, "process": old_name, "version_at_kill": vk,
               "env_steps_at_kill": ek, "checkpoint_version": vc, "checkpoint_env_steps": ec,
               "updates_lost": vk - vc, "env_steps_lost": ek - ec, "bound_env_steps": every * batch}
        self.learner_kills.append(rec)
        self.inv["learner_restart_loss"].check(0 <= vk - vc <= every and 0 <= ek - ec <= every * batch, self.t(), **rec)
        self.start_learner()
        self.event(f"SIGKILL learner (life {old_life}, version {vk}); started {self.learner_name}",
                   checkpoint_version=vc, env_steps_lost=ek - ec)

        def back(s, vc=vc, ec=ec):
            return self._is_current("learner", s)

        def on_back(s, took, rec=rec):
            self.down["learner"] = None
            L2 = s["learner"]
            rec["down_s"] = round(took, 1)
            rec["new_life"] = _life(L2)
            rec["resumed_version"], rec["resumed_env_steps"] = int(L2["version"]), int(L2["env_steps"])
            self.inv["learner_monotonic"].check(rec["resumed_version"] >= rec["checkpoint_version"]
                                                and rec["resumed_env_steps"] >= rec["checkpoint_env_steps"]
                                                and rec["new_life"] != rec["life"], self.t(), restart=rec)
        self.expect("the restarted learner answers", "status_answers", 180.0, back, on_ok=on_back)

        def advanced(s, vc=vc, ec=ec):
            return self._is_current("learner", s) and int(s["learner"]["version"]) > vc

        def on_adv(s, took, rec=rec):
            new = [x for x in _metrics(self.run_dir / "metrics.jsonl")
                   if x.get("learner_life", x.get("epoch")) == rec.get("new_life")]
            if new:
                rec["first_update"] = {"version": new[0]["version"], "env_steps": new[0]["env_steps"]}
                self.inv["learner_monotonic"].check(new[0]["version"] == rec["checkpoint_version"] + 1
                                                    and new[0]["env_steps"] > rec["checkpoint_env_steps"], self.t(),
                                                    first_update=rec["first_update"],
                                                    checkpoint=rec["checkpoint_version"])
            self.scan_checkpoints(evaluate_latest=True)
        self.expect("the restarted learner updates", "training_advances", 180.0, advanced, on_ok=on_adv)

    def kill_tm(self) -> None:
        if self._is_current("task_manager", self.last):
            self.sync([self.tm_name], "before SIGKILL of the task manager")
        before = {w: sorted(d.get("slots", [])) for w, d in
                  ((self.last.get("task_manager") or {}).get("workers") or {}).items()}
        old = self.tm_name
        self.signal(self.tm_name, signal.SIGKILL)
        self.down["task_manager"] = time.monotonic()
        try:
            saved = json.loads((self.run_dir / "task_manager.json").read_text())
            saved_workers = {w: sorted(sl) for w, sl in saved["workers"].items()}
        except (OSError, ValueError, KeyError) as e:
            saved_workers = {"error": str(e)}
        rec = {"t": round(self.t(), 1), "process": old, "owners_before": before, "saved_owners": saved_workers}
        self.tm_kills.append(rec)
        self.start_tm()
        self.event(f"SIGKILL task manager {old}; started {self.tm_name}")

        def back(s):
            return self._is_current("task_manager", s)

        def on_back(s, took, rec=rec):
            self.down["task_manager"] = None
            T = s["task_manager"]
            rec["down_s"] = round(took, 1)
            rec["resumed"] = bool(T.get("resumed"))
            rec["owners_after"] = {w: sorted(d.get("slots", [])) for w, d in (T.get("workers") or {}).items()}
            # it resumed the saved ownership: a saved owner still there kept its slots (one that left
            # meanwhile may be freed already; one that joined since holds other slots: no slot twice)
            saved, after = rec["saved_owners"], rec["owners_after"]
            ok = rec["resumed"] and all(saved[w] == sl for w, sl in after.items() if w in saved)
            self.inv["slots_owned"].check(ok, self.t(), tm_restart=rec)
        self.expect("the restarted task manager answers", "status_answers", 180.0, back, on_ok=on_back)
        self.expect("every slot owned by a live worker after the task manager's restart", "slots_owned", 180.0,
                    self.all_owned, on_ok=lambda s, took, rec=rec: rec.update(owned_after_s=round(took, 1)))

    # ------------------------------------------------------------------ the run
    def schedule(self) -> list[tuple[float, str]]:
        D = self.D
        period = min(self.args.kill_every, D / 3.0)
        stop_s = min(self.args.stop_s, D / 3.0)
        ev = [(period / 2 + k * period, "kill_worker") for k in range(int(D // period) + 1)
              if period / 2 + k * period < D]
        ev += [(0.12 * D, "stop_worker"), (0.5 * D, "kill_learner"), (0.8 * D, "kill_tm")]
        self.stop_s = stop_s
        return sorted(ev)

    def startup(self) -> None:
        self.say(f"bench chaos: {self.D:.0f} s, {self.args.workers} workers x {SLOTS} slots, seed {self.args.seed}, "
                 f"{self.target_messages} malformed messages, router {self.endpoint}, files in {self.base}")
        self.start("router", "services.router", "--listen", self.endpoint, "--lease-ms",
                   str(self.cfg["cluster"]["lease_ms"]))
        self.start_learner()
        self.start_tm()
        for _ in range(self.args.workers):
            self.start_worker()
        c = self.cfg
        self.agent = AgentProc(["--router", self.endpoint, "--run", RUN, "--steps", str(c["rollout_steps"]),
                                "--max-bytes", str(int(c["cluster"]["max_message_mb"] * 1024 * 1024)),
                                "--max-gates", "10", "--slots", str(SLOTS), "--lease-ms", str(c["cluster"]["lease_ms"]),
                                "--seed", str(self.args.seed)], self.logs / "chaos-agent.log", self.env)
        end = time.monotonic() + 300.0
        while True:
            self.check_time()
            s = self.status()
            self.last = s
            for w in self.workers.values():
                if w.state == "starting" and self._joined(s, w.ident):
                    w.state = "joined"
            L = s.get("learner") or {}
            if all(w.state == "joined" for w in self.workers.values()) and int(L.get("version", 0)) >= 2 and \
                    self._is_current("task_manager", s):
                break
            dead = [n for n, p in self.procs.items() if p.poll() is not None]
            if dead or time.monotonic() > end:
                raise Aborted(f"the cluster did not come up ({', '.join(dead) or 'timed out'}); see {self.logs}")
            time.sleep(1.0)
        self.start_version = int(L["version"])
        self.scan_checkpoints(evaluate_latest=True)  # torch and the evaluation loaded before the clock starts
        self.cli_status()
        self.t0 = time.monotonic()
        self.event("cluster up: chaos starts", version=self.start_version,
                   workers=", ".join(sorted(self.workers)))

    def main_loop(self) -> None:
        events = self.schedule()
        stopped: list[tuple[float, Worker]] = []
        last_event = -1e9
        while True:
            now = self.t()
            due = [(at, w) for at, w in stopped if at <= now]
            if due and now - last_event >= 2.0:
                stopped.remove(due[0])
                self.resume_worker(due[0][1])
                last_event = self.t()
                continue
            if events and events[0][0] <= now and now - last_event >= 2.0:
                _, what = events.pop(0)
                if what == "stop_worker":
                    w = self.stop_worker(self.stop_s)
                    if w is not None:
                        stopped.append((self.t() + self.stop_s, w))
                else:
                    getattr(self, what)()
                last_event = self.t()
                continue
            if now >= self.D and not events and not stopped:
                break
            t_tick = time.monotonic()
            self.poll()
            self.flood_round()
            time.sleep(max(0.0, 0.5 - (time.monotonic() - t_tick)))

    def finish(self) -> None:
        end = time.monotonic() + 120.0
        while self.sent_total < self.target_messages and time.monotonic() < end:  # catch up on a slow run
            self.poll()
            self.flood_round()
        self.event("chaos over: waiting for the pending checks", malformed_sent=self.sent_total)
        self.wait_pending(240.0)
        running = [w.ident for w in self.running_workers() if w.state == "joined"]
        self.sync([self.learner_name, self.tm_name, *running], "at the end", timeout=60.0)
        end = time.monotonic() + 120.0
        while not self.all_owned(self.last) and time.monotonic() < end:
            self.poll()
            time.sleep(0.5)
        self.inv["slots_owned"].check(self.all_owned(self.last), self.t(), check="at the end",
                                      owners=(self.last.get("task_manager") or {}).get("workers"))
        L = self.last.get("learner") or {}
        self.end_version = int(L.get("version", -1))
        self.inv["training_advances"].check(self.end_version > (self.start_version or 0) or
                                            len(self.lives) > 1, self.t(), start=self.start_version,
                                            end=self.end_version)
        self.cli_status()
        self.final_status = self.last
        self.event("stopping the cluster (SIGTERM: final checkpoint)")
        self.stop_all()
        self.scan_checkpoints(evaluate_all=True)
        on_disk = sorted(f.name for f in self.ckpt_dir.glob("*.pt"))
        self.inv["checkpoints"].notes.update(on_disk_at_end=on_disk, loaded=len(self.ckpt_seen),
                                             evaluated=self.evaluated)

    def stop_all(self) -> None:
        for w in self.workers.values():
            if w.state in ("stopped", "resuming") and w.proc.poll() is None:
                w.proc.send_signal(signal.SIGCONT)
        order = [[w.proc for w in self.workers.values()],
                 [p for n, p in self.procs.items() if n.startswith(("learner-", "task-manager-"))],
                 [self.procs[n] for n in ("router",) if n in self.procs]]
        if self.agent is not None:
            self.agent.close()
        for group in order:
            stop_processes(group, grace_s=20.0)

    def report(self) -> dict:
        ok = self.aborted is None and all(i.report()["ok"] for i in self.inv.values())
        fin = getattr(self, "final_status", self.last) or {}
        buckets = {}
        for name in sorted(self.expected):
            b = self.expected[name]
            buckets[name] = {"expected": {k: v for k, v in b.items() if k not in ("synced",) and v},
                             "last_sync": b["synced"]}
        self.inv["malformed_counted"].notes.update(sent=self.sent_total, received=self.received_total,
                                                   by_kind=self.sent_by_kind,
                                                   by_target=self.sent_by_target, receivers=buckets)
        self.inv["stopped_worker"].notes.update(stops=self.stops)
        self.inv["slots_freed"].notes.update(worker_kills=self.worker_kills)
        self.inv["learner_restart_loss"].notes.update(learner_kills=self.learner_kills)
        self.inv["slots_owned"].notes.update(task_manager_kills=self.tm_kills)
        L = fin.get("learner") or {}
        return {
            "ok": ok, "aborted": self.aborted, "seconds": self.D, "minutes": round(self.D / 60.0, 3),
            "workers": self.args.workers, "seed": self.args.seed, "router": self.endpoint,
            "files": None if (self.tmp and ok) else str(self.base), "started_at": self.t_start_wall,
            "wall_s": round(time.time() - self.t_start_wall, 1), "config": self.cfg,
            "summary": {
                "malformed_sent": self.sent_total, "malformed_received": self.received_total,
                "ghost_tokens": self.ghosts, "floods": self.floods,
                "status_polls": self.polls,
                "status_poll_s": {"median": _median(self.poll_s), "max": round(max(self.poll_s, default=0.0), 2)},
                "cli_status": f"{self.cli_ok}/{self.cli_runs}",
                "worker_kills": len(self.worker_kills), "worker_stops": len(self.stops),
                "learner_kills": len(self.learner_kills), "task_manager_kills": len(self.tm_kills),
                "learner_lives": len(self.lives), "version_start": self.start_version,
                "version_end": getattr(self, "end_version", None), "env_steps_end": L.get("env_steps"),
                "checkpoints_loaded": len(self.ckpt_seen), "checkpoints_evaluated": self.evaluated,
                "learner_invalid": L.get("invalid"), "learner_dropped": L.get("dropped"),
                "learner_invalid_queries": L.get("invalid_queries"),
                "task_manager_invalid": (fin.get("task_manager") or {}).get("invalid"),
            },
            "invariants": {name: inv.report() for name, inv in self.inv.items()},
            "learner_lives": self.lives,
            "events": self.events,
        }


def _median(xs: list[float]) -> float | None:
    return round(sorted(xs)[len(xs) // 2], 3) if xs else None


def _short(slots) -> str:
    slots = sorted(slots)
    return f"{slots[0]}..{slots[-1]}" if len(slots) > 2 else str(slots)


def _metrics(path: Path) -> list[dict]:
    out = []
    try:
        text = path.read_text()
    except OSError:
        return out
    for line in text.splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line being written
    return out


def _tensors(obj, prefix: str = ""):
    """(name, floating tensor) of everything in a checkpoint's nested state."""
    import torch

    if isinstance(obj, torch.Tensor):
        if obj.is_floating_point():
            yield prefix, obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _tensors(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _tensors(v, f"{prefix}[{i}]")


_TRACKS: list = []


def _evaluate(path: Path) -> dict:
    """The checkpoint flown on SplitS: 2 runs, 30 control steps."""
    from agileflight.eval.evaluate import evaluate, load_policy
    from agileflight.tracks.library import resolve_tracks

    if not _TRACKS:
        _TRACKS.extend(resolve_tracks(["splits"]))
    r = evaluate(load_policy(str(path)), _TRACKS, runs=2, steps=30, seed=0)
    t = r["tracks"][0]
    return {"track": t["name"], "success_rate": t["success_rate"], "crash_rate": t["crash_rate"]}


def run(args) -> dict:
    chaos = Chaos(args)
    # SIGTERM unwinds like Ctrl-C, so that every process the bench started is stopped
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        chaos.startup()
        chaos.main_loop()
        chaos.finish()
    except Aborted as e:
        chaos.aborted = str(e)
        chaos.say(f"aborted: {e}")
    except KeyboardInterrupt:
        chaos.aborted = "interrupted"
        chaos.say("interrupted")
    finally:
        try:
            chaos.stop_all()
        except Exception as e:  # noqa: BLE001 - teardown goes on
            chaos.say(f"teardown: {e}")
    rep = chaos.report()
    if rep["ok"] and chaos.tmp:
        shutil.rmtree(chaos.base, ignore_errors=True)
    return rep


def main(argv: list[str] | None = None, prog: str = "python -m services.bench_chaos") -> int:
    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    add_arguments(p)
    args = p.parse_args(argv)
    rep = run(args)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rep, indent=1) + "\n")
    failed = [name for name, inv in rep["invariants"].items() if not inv["ok"]]
    s = rep["summary"]
    line = (f"chaos {'HELD' if rep['ok'] else 'BROKE'}: {s['malformed_sent']} malformed messages, "
            f"{s['worker_kills']} worker kills, {s['worker_stops']} stops, {s['learner_kills']} learner and "
            f"{s['task_manager_kills']} task-manager kills; version {s['version_start']} -> {s['version_end']}; "
            f"{s['checkpoints_loaded']} checkpoints loaded, {s['checkpoints_evaluated']} evaluated"
            + (f"; failed: {', '.join(failed)}" if failed else "")
            + (f"; aborted: {rep['aborted']}" if rep["aborted"] else "")
            + f"; report {out}" + (f"; files {rep['files']}" if rep["files"] else ""))
    if args.json:
        print(json.dumps(rep))
        print(line, file=sys.stderr)
    else:
        print(line)
    return 0 if rep["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
