"""A worker: stateless simulation slots that act with the learner's latest weights.

    python -m services.worker [--router tcp/HOST:7447] [--run R] [--envs N] [--count K]

Everything comes from the network: it connects, declares its liveliness token
`agileflight/R/alive/worker/<id>`, asks the learner for the run's config and latest weights
(waiting for a learner that is not up yet) and the task manager for its slots, then loops:
step all slots with the current actor, put the rollout on `agileflight/R/rollouts/<id>` and
the per-slot returns on `agileflight/R/returns/<id>`, apply new weights
(`agileflight/R/weights`) and new tracks (`agileflight/R/assign/<id>`) as they arrive.
With max_policy_lag L > 0 it collects again with the same version once the learner has
taken its last rollout (`agileflight/R/taken`), at most L + 1 times. One torch thread; on
a machine shared with the learner, `--nice` lets the learner have its core first.
The loop is `WorkerLoop`; what it computes and when it may collect (or must wait for newer
weights, or gives up waiting after cluster.weights_timeout_s) is
`agileflight.cluster.actor.ActorCore`'s. `--count K` starts K fresh worker processes (a
process that holds a Zenoh session is never forked) and waits for them.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time

from agileflight.cluster.config import DEFAULT_ROUTER
from services.common import (BLOCK, Declared, Inbox, Keys, Stop, default_id, fetch_config, limit_threads, local_router,
                             open_session, passive_openmp, query, setup_logging)

DESCRIPTION = "Stateless simulation slots: weights from the learner, tracks from the task manager."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--router", default=None, help="router endpoint (default: that of the run `make up` started here "
                   f"(runs/.current), else {DEFAULT_ROUTER})")
    p.add_argument("--run", help="run to join (default: the only run the router knows)")
    p.add_argument("--envs", type=int, default=0, help="slots of this worker (default: the config's cluster.envs_per_worker, "
                   "else num_envs / cluster.workers)")
    p.add_argument("--id", default=None, help="worker id (default: worker-<host>-<pid>)")
    p.add_argument("--zenoh-config", default="", help="json5 with more Zenoh settings (TLS, auth)")
    p.add_argument("--lease-ms", type=int, default=5000, help="Zenoh link lease (ms)")
    p.add_argument("--device", default="cpu", help="torch device of this worker's simulation and actor (default: cpu; "
                   "the learner's config.device is the learner's)")
    p.add_argument("--nice", type=int, default=0, help="raise this process's niceness by this much (default: 0; "
                   "`make up` gives workers 5, so that the learner they feed on the same machine keeps its core)")
    p.add_argument("--pace-s", type=float, default=0.0, metavar="S",
                   help="emulate a machine that takes S seconds per rollout: after collecting, wait out the rest of "
                   "S before publishing (benchmarks; default: 0, as fast as this machine collects)")
    p.add_argument("--log-file", default=None)
    p.add_argument("--log-level", default="INFO")
    p.add_argument("--count", "-n", type=int, default=1, help="worker processes to start (default: 1)")


class _Gone(Exception):
    """Stopped (SIGTERM, Ctrl-C) while waiting: the worker exits with status 0."""


def run(args) -> int:
    passive_openmp()
    log = setup_logging("worker", args.log_level, args.log_file)
    limit_threads(1)
    if args.nice:
        os.nice(args.nice)
    from agileflight.cluster import wire

    stop = Stop().install()
    if args.router is None:
        args.router = local_router()[0]
    ident = args.id or default_id("worker")
    wire.check_name(ident)
    if not args.pace_s >= 0.0:  # also NaN
        log.error("--pace-s %s: must be >= 0 seconds (0: no pacing)", args.pace_s)
        return 2
    try:
        session = open_session("client", args.router, args.lease_ms, args.zenoh_config, stop=stop)
    except ConnectionError as e:
        log.error("%s", e)
        return 1 if not stop.is_set() else 0
    declared = Declared(session)
    try:
        return WorkerLoop(args, log, stop, ident, session, declared).serve()
    except _Gone:
        return 0
    finally:
        declared.close()


class WorkerLoop:
    """One worker process on its session: it finds the run, takes the config and the weights
    from the learner and its slots from the task manager, then collects and publishes
    rollouts until stopped or training is over. What it computes, and when it may collect, is
    `ActorCore`'s; this class decodes what arrives, hands it to the core, and encodes and puts
    what the core produced."""

    def __init__(self, args, log, stop: Stop, ident: str, session, declared: Declared) -> None:
        from agileflight.cluster import wire

        self.wire = wire
        self.args = args
        self.log = log
        self.stop = stop
        self.ident = ident
        self.session = session
        self.declared = declared
        self.run_name = ""
        self.keys: Keys | None = None
        # from the run's config (make_core)
        self.core = None  # ActorCore
        self.slots = 0
        self.limits = None  # wire.Limits of what we accept
        self.actor_shapes: dict = {}  # what incoming weights must match
        self.drops = None  # wire.DropCounter of the messages we dropped
        # declared on the session (declare)
        self.rollout_publisher = None
        self.returns_publisher = None
        self.wake = threading.Event()  # set by every inbox put
        self.weights_inbox = Inbox(8, self.wake)
        self.assign_inbox = Inbox(0, self.wake)
        self.taken_inbox = Inbox(8, self.wake)
        self.timing = {"collect_s": 0.0, "wait_s": 0.0, "encode_s": 0.0, "publish_s": 0.0}
        if args.pace_s:  # what the emulated machine waited, and how often this one was slower than it
            self.timing.update(pace_wait_s=0.0, pace_overruns=0)

    # ------------------------------------------------------------------ the process
    def serve(self) -> int:
        self.run_name = self.args.run or self.wait_for(f"a learner on {self.args.router}", self.discover_run)
        self.keys = Keys(self.run_name)
        self.declared.add(self.session.liveliness().declare_token(self.keys.alive("worker", self.ident)))
        self.make_core(self.wait_for(f"the learner of run {self.run_name}",
                                     lambda: fetch_config(self.session, self.run_name, self.log)))
        self.declare()
        self.wait_for("weights", self.get_weights)
        if self.core.training_finished:
            self.log.info("training of run %s is finished", self.run_name)
            return 0
        self.wait_for("the task manager", self.get_assignment)
        self.log.info("worker %s: run %s, %d slots, version %d", self.ident, self.run_name, self.slots,
                      self.core.version)
        while not self.stop.is_set():
            self.take_all()
            if self.core.training_finished:
                self.log.info("training of run %s is finished: worker exits", self.run_name)
                break
            if not self.wait_until_collectable():
                continue
            self.collect_and_publish()
        return 0

    def wait_for(self, what: str, fn, every: float = 1.0):
        """fn()'s first value that is not None, called every `every` seconds; says once that
        it waits for `what`. Raises _Gone when stopped meanwhile."""
        warned = False
        while True:
            out = fn()
            if out is not None:
                return out
            if not warned:
                self.log.info("waiting for %s ...", what)
                warned = True
            if self.stop.wait(every):
                raise _Gone

    # ------------------------------------------------------------------ joining
    def discover_run(self) -> str | None:
        """The only run whose learner answers on this router (None: none yet)."""
        runs = sorted({Keys.run_of(key) for key, _, ok in query(self.session, "agileflight/*/learner/config", timeout=2.0)
                       if ok})
        if len(runs) > 1:
            raise SystemExit(f"several runs on this router ({', '.join(runs)}): pass --run")
        return runs[0] if runs else None

    def make_core(self, cfg) -> None:
        from agileflight.cluster.actor import ActorCore, worker_seed

        cfg.device = self.args.device
        cluster_cfg = cfg.cluster
        self.slots = self.args.envs or cluster_cfg.slots_per_worker(cfg.num_envs)
        self.core = ActorCore(cfg, self.slots, seed=worker_seed(cfg.seed, self.ident), device=cfg.device)
        self.limits = self.wire.run_limits(cfg)
        self.actor_shapes = self.core.actor_shapes()
        self.drops = self.wire.DropCounter("message", interval=cluster_cfg.warn_every_s, logger=self.log)

    def declare(self) -> None:
        keys, session, add = self.keys, self.session, self.declared.add
        add(session.declare_subscriber(keys.weights, lambda s: self.weights_inbox.put(s.payload.to_bytes())))
        add(session.declare_subscriber(keys.taken, lambda s: self.taken_inbox.put(s.payload.to_bytes())))
        add(session.declare_subscriber(keys.assign(self.ident), lambda s: self.assign_inbox.put(s.payload.to_bytes())))
        self.rollout_publisher = add(session.declare_publisher(keys.rollouts(self.ident), congestion_control=BLOCK))
        self.returns_publisher = add(session.declare_publisher(keys.returns(self.ident), congestion_control=BLOCK))

    def get_weights(self) -> bool | None:
        """The learner answers the weights query; later weights come by put."""
        datas = self.weights_inbox.drain() + [data for _, data, ok in query(self.session, self.keys.weights, timeout=2.0)
                                              if ok]
        return True if self.take_weights(datas) or self.core.has_weights else None

    def get_assignment(self) -> bool | None:
        """Our slots and their tracks: pushed to us, or the answer to our hello."""
        self.take_assignments(self.assign_inbox.drain())
        if self.core.env is not None:
            return True
        hello = self.wire.encode_hello(self.ident, self.slots)
        # generous: a task manager may build hundreds of new tracks for us first
        self.take_assignments([data for _, data, ok in query(self.session, self.keys.tasks_assign(self.ident),
                                                             payload=hello, timeout=60.0) if ok])
        return True if self.core.env is not None else None

    # ------------------------------------------------------------------ what arrives
    def take_weights(self, datas) -> bool:
        """Decode weights messages and give the valid ones to the core; True when it loaded one."""
        wire = self.wire
        offers = []
        for data in datas:
            try:
                offers.append(wire.decode_weights(data, self.actor_shapes, self.limits))
            except wire.MessageError as e:
                self.drops.drop(e, source="weights")
        choice = self.core.take_weights(offers)
        if choice.stale:
            self.drops.drop(wire.MessageError("stale", f"weights version {choice.chosen.version} < {self.core.version}"),
                            "weights")
        if choice.new_learner:
            self.log.info("new learner (life %s): taking its version %d", choice.chosen.learner_life,
                          choice.chosen.version)
        return choice.loaded

    def take_taken_messages(self, datas) -> None:
        """taken/1: how far the learner has taken our rollouts."""
        wire = self.wire
        for data in datas:
            try:
                learner_life, _, seqs = wire.decode_taken(data, self.limits)
            except wire.MessageError as e:
                self.drops.drop(e, source="taken")
                continue
            if self.ident in seqs:
                self.core.note_taken(learner_life, seqs[self.ident])

    def take_assignments(self, datas) -> None:
        wire = self.wire
        for data in datas:
            try:
                assignment = wire.decode_assign(data, self.limits)
                if assignment.worker != self.ident:
                    raise wire.MessageError("owner", f"assignment for {assignment.worker}")
                if not assignment.full and self.core.env is None:
                    raise wire.MessageError("owner", "partial assignment before the first full one")
                self.core.assign(assignment.slots, assignment.task_ids, assignment.tracks, assignment.full)
                if assignment.full:
                    self.log.info("assigned slots %s", _short(assignment.slots.tolist()))
            except wire.MessageError as e:
                self.drops.drop(e, source="task manager")
            except ValueError as e:  # tracks that do not fit this worker
                self.drops.drop(wire.MessageError("range", str(e)[:200]), source="task manager")

    def take_all(self) -> None:
        self.take_weights(self.weights_inbox.drain())
        self.take_taken_messages(self.taken_inbox.drain())
        self.take_assignments(self.assign_inbox.drain())

    # ------------------------------------------------------------------ the loop
    def wait_until_collectable(self) -> bool:
        """Wait while the core says so (`ActorCore.wait_decision`), taking what arrives; False
        when the worker was stopped or training finished meanwhile."""
        from agileflight.cluster.actor import TIMED_OUT, WAIT

        core = self.core
        decision = core.wait_decision(0.0)
        if decision != WAIT:
            self.timing["wait_s"] = 0.0
            return True
        t0 = time.perf_counter()
        started = time.monotonic()
        while decision == WAIT and not self.stop.is_set():
            self.wake.wait(min(0.5, core.wait_left_s(time.monotonic() - started)))
            self.wake.clear()
            self.take_all()
            if core.training_finished:
                break
            decision = core.wait_decision(time.monotonic() - started)
        self.timing["wait_s"] = time.perf_counter() - t0
        if self.stop.is_set() or core.training_finished:
            return False
        if decision == TIMED_OUT:
            # Weights put while our link was down are lost (a learner restarted meanwhile puts its
            # first ones once, and updates on rollouts acted by them): ask for the latest first.
            if self.take_weights([data for _, data, ok in query(self.session, self.keys.weights, timeout=2.0) if ok]):
                self.log.info("no weights came for %.0f s: took version %d from the learner", core.weights_timeout_s,
                              core.version)
                return True
            self.log.warning("no newer weights for %.0f s: acting again with version %d", core.weights_timeout_s,
                             core.version)
            core.give_up_waiting()
        return True

    def collect_and_publish(self) -> None:
        wire, timing = self.wire, self.timing
        collected = self.core.collect()
        timing["collect_s"] = collected.collect_s
        if self.args.pace_s:
            # a machine of fixed speed: its rollout is ready pace_s after collection began
            rest = self.args.pace_s - collected.collect_s
            timing["pace_wait_s"] = max(rest, 0.0)
            timing["pace_overruns"] += rest < 0
            if rest > 0 and self.stop.wait(rest):
                return
        t0 = time.perf_counter()
        e = collected.episodes
        ep = wire.episodes_to_arrays(e.returns, e.gates, e.laps, e.crashed, e.success, e.best)
        data = wire.encode_rollout(collected.rollout, self.ident, collected.seq, self.core.learner_life, collected.slots,
                                   collected.task_ids, ep, timing)
        returns = wire.encode_returns(self.ident, collected.seq, collected.rollout.version, collected.slots,
                                      collected.task_ids, collected.returns, collected.summary,
                                      {"dropped": self.drops.total, "rollout_bytes": len(data), **timing,
                                       **{f"dropped.{k}": v for k, v in self.drops.counts.items()}},
                                      crash_rates=collected.crash_rates)
        t1 = time.perf_counter()
        if len(data) > self.limits.max_bytes:  # the learner would drop it unread
            self.log.error("rollout %d is %d bytes (%.1f MiB), more than cluster.max_message_mb (%d bytes): not "
                           "sent; raise cluster.max_message_mb or give this worker fewer slots (--envs)", collected.seq,
                           len(data), len(data) / 2**20, self.limits.max_bytes)
            self.returns_publisher.put(returns)
            return
        self.rollout_publisher.put(data)
        self.returns_publisher.put(returns)
        timing["encode_s"] = t1 - t0
        timing["publish_s"] = time.perf_counter() - t1


def _short(slots: list[int]) -> str:
    return f"{slots[0]}..{slots[-1]} ({len(slots)})" if len(slots) > 3 else str(slots)


def run_many(args) -> int:
    """`--count N`: N fresh worker processes, each with its own session (this one holds none);
    SIGTERM and Ctrl-C are passed on to them. The exit status is the worst of theirs."""
    from services.processes import service_env, start_module, stop_processes

    if args.router is None:
        args.router = local_router()[0]
    argv = ["--router", args.router, "--lease-ms", str(args.lease_ms), "--log-level", args.log_level]
    for flag, value in (("--run", args.run), ("--zenoh-config", args.zenoh_config), ("--device", args.device)):
        if value:
            argv += [flag, value]
    if args.envs:
        argv += ["--envs", str(args.envs)]
    env = service_env(threads=1)
    procs = []
    for i in range(args.count):
        extra = ["--id", f"{args.id}-{i}"] if args.id else []
        if args.log_file:
            root, ext = os.path.splitext(args.log_file)
            extra += ["--log-file", f"{root}-{i}{ext or '.log'}"]
        procs.append(start_module("services.worker", [*argv, *extra], env=env))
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
        stop_processes(procs, grace_s=30.0)
    return max((p.returncode or 0) for p in procs) if procs else 0


def _run_or_many(args) -> int:
    return run(args) if args.count <= 1 else run_many(args)


def main(argv: list[str] | None = None, prog: str = "python -m services.worker") -> int:
    from services.common import service_main

    return service_main("services.worker", DESCRIPTION, add_arguments, _run_or_many, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
