"""The learner service: rollouts in, PPO updates, weights out; checkpoints and status served.

    python -m services.learner --config CONFIG [key=value ...] [--run R] [--router E]

Keys (run R): subscribes `agileflight/R/rollouts/*` and the workers' liveliness
`agileflight/R/alive/worker/*`; puts `agileflight/R/weights` after every update (and answers
it as a queryable, for workers that join late) and, with max_policy_lag > 0,
`agileflight/R/taken` as an update starts; answers `agileflight/R/learner/status`,
`.../learner/config` and `.../learner/checkpoint?which=latest|best|best_val|<version>`. The batching,
the policy-lag filter, the update and the order of a step (`LearnerCore.step`: what the
update takes, the update, the weights, the checkpoint) are `agileflight.cluster.learner.LearnerCore`'s;
`LearnerLoop` only wires them to the network. Restarted on the same run directory it resumes from the
latest checkpoint. SIGTERM/SIGINT: a final checkpoint, then the session is closed.
"""
from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path

import zenoh

from services.common import (BLOCK, Declared, Inbox, Keys, Stop, add_service_arguments, config_from_arguments, default_id,
                             learner_openmp, open_session, peek_max_policy_lag, saved_config,
                             service_main, setup_logging)


DESCRIPTION = ("Gathers rollouts, drops samples older than cluster.max_policy_lag, updates PPO, publishes weights, "
               "writes checkpoints, answers status and checkpoint queries. Resumes from "
               "runs/<run>/checkpoints/latest.pt when it exists.")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_service_arguments(p, "experiment YAML (default: runs/<run>/config.yaml of a run that exists)",
                          "do not resume from runs/<run>/checkpoints (refuse if one exists)")


def load_config(args):
    """The run's ClusterRunConfig: --config (+ overrides), else the resolved config of runs/<run>/."""
    from agileflight.config import ConfigError

    saved = saved_config(args)
    cfg = config_from_arguments(args) or (config_from_arguments(args, saved) if saved and saved.exists() else None)
    if cfg is None:
        raise ConfigError("give --config, or --run of a run that exists under --runs-dir")
    return cfg


def run(args) -> int:
    learner_openmp(peek_max_policy_lag(args))
    log = setup_logging("learner", args.log_level, args.log_file)
    import torch

    from agileflight.cluster.learner import LearnerCore

    cfg = load_config(args)
    cluster_cfg = cfg.cluster
    torch.set_num_threads(cluster_cfg.learner_threads or cfg.threads or os.cpu_count() or 1)
    run_dir = Path(args.runs_dir) / cfg.run
    if args.fresh and (run_dir / "checkpoints" / "latest.pt").exists():
        log.error("%s already holds a run: drop --fresh to resume it, or choose another run name", run_dir)
        return 2
    stop = Stop().install()
    core = LearnerCore(cfg, run_dir, resume=not args.fresh, log=log.info)
    if core.resumed_from:
        log.info("resumed from %s: version %d, %d env-steps", core.resumed_from, core.version, core.env_steps)
    if core.store.latest_version() is None:
        core.save()  # version 0: there is always a checkpoint to pull and to resume from
    router = args.router or cluster_cfg.router
    try:
        session = open_session("client", router, cluster_cfg.lease_ms, args.zenoh_config if args.zenoh_config is not None
                               else cluster_cfg.zenoh_config, stop=stop)
    except ConnectionError as e:
        log.error("%s", e)
        return 1
    return LearnerLoop(log, stop, cfg, core, router, session, Declared(session)).serve()


class LearnerLoop:
    """The learner on its session: rollouts and liveliness in (Zenoh callbacks only queue
    them), weights, taken/1 and the answers to queries out. The order of an update (what it
    takes, the update, the weights, the checkpoint) is `LearnerCore.step`'s."""

    def __init__(self, log, stop: Stop, cfg, core, router: str, session, declared: Declared) -> None:
        from agileflight.cluster import wire
        from agileflight.config import to_dict

        self.wire = wire
        self.log = log
        self.stop = stop
        self.cfg = cfg
        self.cluster_cfg = cfg.cluster
        self.core = core
        self.router = router
        self.session = session
        self.declared = declared
        self.keys = Keys(cfg.run)
        self.limits = wire.run_limits(cfg)  # with the optional rollout fields of this run's actor
        self.drops = wire.DropCounter("rollout", interval=self.cluster_cfg.warn_every_s, logger=log)
        self.query_drops = wire.DropCounter("query", interval=self.cluster_cfg.warn_every_s, logger=log)
        self.query_lock = threading.Lock()  # queries are answered on Zenoh's threads
        self.ident = default_id("learner")
        self.wake = threading.Event()  # set by every inbox put
        self.rollout_inbox = Inbox(0, self.wake, max_bytes=int(self.cluster_cfg.rollout_queue_mb * 1024 * 1024))
        self.liveliness_inbox = Inbox(0, self.wake)
        # what the query callbacks answer with (replaced, never mutated)
        self.config_bytes = wire.encode_config(cfg.run, to_dict(cfg), core.learner_life)
        self.weights_bytes: bytes | None = None
        self.status_bytes = b""
        self.checkpoint_index: dict = {}
        self.weights_publisher = None
        self.taken_publisher = None

    # ------------------------------------------------------------------ the process
    def serve(self) -> int:
        core = self.core
        self.refresh_status()
        self.declare()
        self.publish_weights()
        self.log.info("learner %s of run %s: version %d, %d env-steps, max_policy_lag %d, router %s",
                      self.ident, self.cfg.run, core.version, core.env_steps, self.cluster_cfg.max_policy_lag, self.router)
        last_status = time.monotonic()
        last_log = time.monotonic()
        rc = 0
        try:
            while not self.stop.is_set():
                self.wake.wait(0.1)
                self.wake.clear()
                self.handle_liveliness()
                self.offer_rollouts()
                result = core.step(self.announce_taken, self.publish_weights)
                if result.record is not None:
                    self.refresh_status()
                    if time.monotonic() - last_log >= self.cfg.log_every_s:
                        last_log = time.monotonic()
                        self.log_update(result.record)
                if result.finished_now:
                    self.log.info("training finished at %d env-steps (version %d); serving checkpoints until stopped",
                                  core.env_steps, core.version)
                if time.monotonic() - last_status >= self.cluster_cfg.status_every_s:
                    last_status = time.monotonic()
                    self.refresh_status()
        except Exception:
            self.log.exception("learner failed")
            rc = 1
        finally:
            try:
                path = core.save()
                self.log.info("final checkpoint %s (version %d, %d env-steps)", path, core.version, core.env_steps)
            finally:
                core.metrics.close()
                self.declared.close()
        return rc

    def declare(self) -> None:
        keys, session, add = self.keys, self.session, self.declared.add
        add(session.declare_subscriber(
            keys.rollouts_all, lambda s: self.rollout_inbox.put((str(s.key_expr), s.payload.to_bytes(), time.time()))))
        add(session.liveliness().declare_subscriber(
            keys.alive_workers,
            lambda s: self.liveliness_inbox.put((Keys.last(s.key_expr), s.kind == zenoh.SampleKind.PUT)),
            history=True))
        self.weights_publisher = add(session.declare_publisher(keys.weights, congestion_control=BLOCK))
        self.taken_publisher = add(session.declare_publisher(keys.taken))
        add(session.declare_queryable(keys.weights, self.on_weights_query))
        add(session.declare_queryable(keys.learner_all, self.on_learner_query))
        add(session.liveliness().declare_token(keys.alive("learner", self.ident)))

    def log_update(self, record: dict) -> None:
        self.log.info("version %d | %.2fM env-steps | %.0f steps/s | %d rollouts from %d workers | lag %.1f | "
                      "ret %.2f | success %.2f | std %.3f", record["version"], record["env_steps"] / 1e6,
                      self.core.env_steps_per_s(), record["rollouts"], record["workers"], record["lag_mean"],
                      record.get("ep_return", float("nan")), record.get("success_rate", float("nan")),
                      record.get("action_std", float("nan")))

    # ------------------------------------------------------------------ what arrives (main thread)
    def handle_liveliness(self) -> None:
        for worker, up in self.liveliness_inbox.drain():
            (self.core.worker_joined if up else self.core.worker_left)(worker)
            if not up:
                self.log.info("worker %s left", worker)

    def offer_rollouts(self) -> None:
        wire, core = self.wire, self.core
        for key, data, _received in self.rollout_inbox.drain():
            t0 = time.perf_counter()
            try:
                msg = wire.decode_rollout(data, self.limits)
                if msg.worker != Keys.last(key):
                    raise wire.MessageError("field", f"worker {msg.worker!r} published on {key}")
                core.offer(msg)
            except wire.MessageError as e:
                self.drops.drop(e, source=Keys.last(key))
            core.time["decode"] += time.perf_counter() - t0

    # ------------------------------------------------------------------ what goes out
    def publish_weights(self) -> None:
        data = self.wire.encode_weights(self.core.policy_state(), self.core.learner_life, done=self.core.finished)
        self.weights_bytes = data
        self.weights_publisher.put(data)

    def announce_taken(self, version: int, seqs: dict[str, int]) -> None:
        """taken/1 as the update of `version` starts: each worker's last rollout it takes."""
        self.taken_publisher.put(self.wire.encode_taken(self.core.learner_life, version, seqs))

    def refresh_status(self) -> None:
        core = self.core
        status = core.status()
        status["invalid"] = dict(self.drops.counts)
        status["invalid_queries"] = dict(self.query_drops.counts)  # by kind: key (unknown), parameter
        status["dropped"] = {**status["dropped"], "queue_overflow": self.rollout_inbox.overflow}
        status["id"] = self.ident
        self.status_bytes = self.wire.encode_status("learner_status/1", status)
        self.checkpoint_index = {"latest": core.store.latest_version(), "versions": list(core.store.index["versions"]),
                                 "best": core.store.index.get("best"), "best_metric": core.store.index.get("best_metric")}

    # ------------------------------------------------------------------ queries (Zenoh's threads)
    def on_weights_query(self, q: zenoh.Query) -> None:
        data = self.weights_bytes
        if data is not None:
            q.reply(self.keys.weights, data)

    def bad_query(self, kind: str, why: str) -> None:
        with self.query_lock:
            self.query_drops.drop(why, kind=kind)

    def on_learner_query(self, q: zenoh.Query) -> None:
        keys, wire = self.keys, self.wire
        try:
            key = str(q.key_expr)
            key_expr = zenoh.KeyExpr(key)
            answered = False
            if key_expr.intersects(keys.learner_status):
                q.reply(keys.learner_status, self.status_bytes)
                answered = True
            if key_expr.intersects(keys.learner_config):
                q.reply(keys.learner_config, self.config_bytes)
                answered = True
            if key == keys.learner_checkpoint:
                which = q.parameters.get("which") or "latest"
                q.reply(keys.learner_checkpoint, _checkpoint_reply(self.core, self.checkpoint_index, which))
                answered = True
            if not answered:
                self.bad_query("key", f"unknown learner query {key!r} (status, config, checkpoint)")
                q.reply_err(wire.encode_error(f"unknown learner query {key!r} (status, config, checkpoint)"))
        except BadQuery as e:
            self.bad_query("parameter", str(e))
            q.reply_err(wire.encode_error(str(e)))
        except LookupError as e:
            q.reply_err(wire.encode_error(str(e)))
        except Exception as e:  # noqa: BLE001 - a query never takes the service down
            self.log.warning("query %s failed: %s", q.key_expr, e)
            try:
                q.reply_err(wire.encode_error(f"learner error: {e}"))
            except Exception:  # noqa: BLE001
                pass


class BadQuery(LookupError):
    """A malformed query (a `which=` that is no version): answered with an error and counted."""


def _checkpoint_reply(core, index: dict, which: str) -> bytes:
    from agileflight.cluster import wire

    asked = which
    if which == "latest":
        version, metric = index["latest"], None
    elif which == "best":
        version, metric = index["best"], index["best_metric"]
        if version is None:
            raise LookupError("no best checkpoint yet (no finished episodes scored)")
    elif which == "best_val":
        path = core.checkpoint_path("best_val")
        if not path.exists():
            raise LookupError("no validated checkpoint yet (validation.every is 0, or no validation has run)")
        best = core.validation.best
        # the update count when it was flown; a restarted learner reads it from the file
        version = core.validation.best_iteration
        if version is None:
            from agileflight.rl.checkpoint import load_checkpoint

            version = int(load_checkpoint(path)["iteration"])
        return wire.encode_checkpoint(version, asked, best, path.read_bytes())
    else:
        try:
            version = int(which)
        except ValueError:
            raise BadQuery(f"which={which!r}: expected latest, best, best_val or a version number") from None
        metric = None
        if version == index["best"]:
            which, metric = "best", index["best_metric"]
        elif version == index["latest"]:
            which = "latest"
        elif version not in index["versions"]:
            raise LookupError(f"no checkpoint of version {version} (kept: {index['versions']}, best: {index['best']})")
    if version is None:
        raise LookupError("no checkpoint yet")
    path = core.checkpoint_path(which if which in ("latest", "best") else version)
    return wire.encode_checkpoint(version, asked, metric, Path(path).read_bytes())


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    return service_main("services.learner", DESCRIPTION, add_arguments, run, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
