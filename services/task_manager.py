"""The task manager service: the run's task set behind Zenoh.

    python -m services.task_manager --config CONFIG [key=value ...] [--run R] [--router E]

Keys (run R): answers `agileflight/R/tasks/assign/<worker>` (a joining worker's hello ->
its slots and tracks) and `agileflight/R/tasks/status`; subscribes the slot returns
`agileflight/R/returns/*` and puts the new tracks of switched slots on
`agileflight/R/assign/<worker>`; watches `agileflight/R/alive/worker/*` and frees the slots
of a worker whose token disappears. The switching itself is the task set's
(`agileflight.cluster.task_manager.TaskManagerCore`); `TaskManagerLoop` only moves messages
between the network and it. Its state is runs/R/task_manager.json; a
restarted task manager resumes from it. SIGTERM/SIGINT: the state is written, the session closed.
"""
from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import zenoh

from services.common import (BLOCK, Declared, Inbox, Keys, Stop, add_service_arguments, config_from_arguments, default_id,
                             fetch_config, open_session, passive_openmp, service_main, setup_logging)


DESCRIPTION = ("The task set behind Zenoh: slot returns in, switched tracks out; frees the slots of workers that "
               "disappear. Resumes from runs/<run>/task_manager.json.")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_service_arguments(p, "experiment YAML (default: the learner's config, fetched over Zenoh)",
                          "ignore a saved state (runs/<run>/task_manager.json)")


def run(args) -> int:
    passive_openmp()
    log = setup_logging("task-manager", args.log_level, args.log_file)
    stop = Stop().install()
    cfg = config_from_arguments(args)
    if cfg is None and (not args.run or not args.router):
        print("error: give --config, or --run and --router to take the learner's config", file=sys.stderr)
        return 2
    cluster_cfg = cfg.cluster if cfg else None
    router = args.router or cluster_cfg.router
    zenoh_file = args.zenoh_config if args.zenoh_config is not None else (cluster_cfg.zenoh_config if cluster_cfg else "")
    try:
        session = open_session("client", router, cluster_cfg.lease_ms if cluster_cfg else 5000, zenoh_file, stop=stop)
    except ConnectionError as e:
        log.error("%s", e)
        return 1
    declared = Declared(session)
    try:
        if cfg is None:
            while cfg is None and not stop.is_set():
                cfg = fetch_config(session, args.run, log)
                if cfg is None:
                    log.info("waiting for the learner's config ...")
                    stop.wait(1.0)
            if cfg is None:
                return 0
        return TaskManagerLoop(args, log, stop, cfg, session, declared).serve()
    finally:
        declared.close()


class TaskManagerLoop:
    """The task manager on its session: hellos, returns and liveliness in (Zenoh callbacks
    only queue them), the core's answers and switched tracks out. The task set is touched by
    the main thread only (`serve`); what it decides is `TaskManagerCore`'s."""

    def __init__(self, args, log, stop: Stop, cfg, session, declared: Declared) -> None:
        from agileflight.cluster import wire
        from agileflight.cluster.task_manager import TaskManagerCore

        self.wire = wire
        self.args = args
        self.log = log
        self.stop = stop
        self.cfg = cfg
        self.cluster_cfg = cfg.cluster
        self.session = session
        self.declared = declared
        self.keys = Keys(cfg.run)
        self.core = TaskManagerCore(cfg, Path(args.runs_dir) / cfg.run, resume=not args.fresh, log=log.info)
        if self.core.resumed:
            log.info("resumed from %s: %d workers, %d slots, %d switches", self.core.state_path, len(self.core.workers),
                     len(self.core.tasks.active_slots), self.core.tasks.switches)
        self.limits = wire.Limits(max_bytes=self.cluster_cfg.max_message_bytes)
        self.drops = wire.DropCounter("message", interval=self.cluster_cfg.warn_every_s, logger=log)
        self.query_drops = wire.DropCounter("query", interval=self.cluster_cfg.warn_every_s, logger=log)
        self.query_lock = threading.Lock()  # queries are answered on Zenoh's threads
        self.ident = default_id("task-manager")
        self.wake = threading.Event()  # set by every inbox put
        self.returns_inbox = Inbox(0, self.wake)
        self.hello_inbox = Inbox(0, self.wake)  # (key, payload, answer box, answered event) of hello queries
        self.liveliness_inbox = Inbox(0, self.wake)
        self.status_bytes = b""  # what status queries are answered with (replaced, never mutated)
        self.assign_publishers: dict[str, zenoh.Publisher] = {}

    # ------------------------------------------------------------------ the process
    def serve(self) -> int:
        self.refresh_status()
        self.declare()
        self.log.info("task manager %s of run %s on %s", self.ident, self.cfg.run, self.args.router or self.cluster_cfg.router)
        last_status = time.monotonic()
        rc = 0
        try:
            while not self.stop.is_set():
                self.wake.wait(0.2)
                self.wake.clear()
                self.handle_liveliness()
                self.answer_hellos()
                self.handle_returns()
                for worker in self.core.reap():
                    self.drop_publisher(worker)
                self.core.maybe_save()
                if time.monotonic() - last_status >= self.cluster_cfg.status_every_s:
                    last_status = time.monotonic()
                    self.refresh_status()
        except Exception:
            self.log.exception("task manager failed")
            rc = 1
        finally:
            self.core.close()
            self.log.info("state written to %s", self.core.state_path)
        return rc

    def declare(self) -> None:
        keys, session, add = self.keys, self.session, self.declared.add
        add(session.declare_subscriber(keys.returns_all,
                                       lambda s: self.returns_inbox.put((str(s.key_expr), s.payload.to_bytes()))))
        add(session.liveliness().declare_subscriber(
            keys.alive_workers,
            lambda s: self.liveliness_inbox.put((Keys.last(s.key_expr), s.kind == zenoh.SampleKind.PUT)),
            history=True))
        add(session.declare_queryable(keys.tasks_all, self.on_tasks_query))
        add(session.liveliness().declare_token(keys.alive("task-manager", self.ident)))

    def refresh_status(self) -> None:
        status = self.core.status()
        status["invalid"] = dict(self.drops.counts)
        status["invalid_queries"] = dict(self.query_drops.counts)  # by kind: key (unknown)
        status["id"] = self.ident
        self.status_bytes = self.wire.encode_status("tm_status/1", status)

    # ------------------------------------------------------------------ queries (Zenoh's threads)
    def on_tasks_query(self, q: zenoh.Query) -> None:
        key = str(q.key_expr)
        if zenoh.KeyExpr(key).intersects(self.keys.tasks_status):
            try:
                q.reply(self.keys.tasks_status, self.status_bytes)
            except Exception as e:  # noqa: BLE001
                self.log.warning("status query failed: %s", e)
            return
        if key.startswith(f"{self.keys.root}/tasks/assign/"):
            # answered on the main thread: the task set is not shared with Zenoh's threads
            answered = threading.Event()
            box = {}
            payload = q.payload.to_bytes() if q.payload is not None else b""
            self.hello_inbox.put((key, payload, box, answered))
            if answered.wait(60.0) and "reply" in box:
                ok, data = box["reply"]
                (q.reply(key, data) if ok else q.reply_err(data))
            return
        with self.query_lock:  # counted by kind, as bad messages are
            self.query_drops.drop(f"unknown tasks query {key!r}", kind="key")
        q.reply_err(self.wire.encode_error(f"unknown tasks query {key!r} (status, assign/<worker>)"))

    # ------------------------------------------------------------------ what arrives (main thread)
    def handle_liveliness(self) -> None:
        for worker, up in self.liveliness_inbox.drain():
            if up:
                self.core.alive(worker)
            else:
                self.core.gone(worker)
                self.drop_publisher(worker)

    def answer_hellos(self) -> None:
        wire = self.wire
        for key, payload, box, answered in self.hello_inbox.drain():
            try:
                worker, n = wire.decode_hello(payload, self.limits)
                if worker != Keys.last(key):
                    raise wire.MessageError("field", f"hello from {worker!r} on {key}")
                push = self.core.hello(worker, n)
                box["reply"] = (True, wire.encode_assign(push.worker, True, push.slots, push.task_ids, push.tracks))
            except wire.MessageError as e:
                self.drops.drop(e, source=Keys.last(key))
                box["reply"] = (False, wire.encode_error(str(e)))
            finally:
                answered.set()

    def handle_returns(self) -> None:
        wire = self.wire
        for key, data in self.returns_inbox.drain():
            try:
                msg = wire.decode_returns(data, self.limits)
                if msg.worker != Keys.last(key):
                    raise wire.MessageError("field", f"worker {msg.worker!r} published on {key}")
                for push in self.core.returns(msg):
                    self.send(push)
            except wire.MessageError as e:
                self.drops.drop(e, source=Keys.last(key))

    # ------------------------------------------------------------------ what goes out
    def send(self, push) -> None:
        """Tracks for a worker's slots (all of them, or the switched ones) on its assign key."""
        publisher = self.assign_publishers.get(push.worker)
        if publisher is None:
            publisher = self.assign_publishers[push.worker] = self.declared.add(
                self.session.declare_publisher(self.keys.assign(push.worker), congestion_control=BLOCK))
        publisher.put(self.wire.encode_assign(push.worker, push.full, push.slots, push.task_ids, push.tracks))

    def drop_publisher(self, worker: str) -> None:
        publisher = self.assign_publishers.pop(worker, None)
        if publisher is not None:
            self.declared.undeclare(publisher)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    return service_main("services.task_manager", DESCRIPTION, add_arguments, run, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
