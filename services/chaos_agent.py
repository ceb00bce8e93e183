"""The Zenoh side of `agileflight bench chaos`: status snapshots and floods of malformed messages.

    python -m services.chaos_agent --router E --run R --steps T --max-bytes B [--seed S]

A fresh process with one Zenoh session (the bench itself holds none, since it starts and
kills processes). It reads one JSON request per line on stdin and answers one JSON line on
stdout (its log goes to stderr):

- `{"op": "status"}`: what `agileflight status --json` prints (services/status.py,
  `snapshot`), plus `weights`: the learner's published weights, decoded and checked (finite,
  |w| <= 1e6), with their version and learner life.
- `{"op": "flood", "counts": {rollout, returns, hello, learner_query, tm_query, weights,
  taken, assign}, "workers": [ids], "size": [targets]}`: that many malformed messages
  (services/chaos_messages.py) to the learner's rollout key, the task manager's returns and
  hello keys, bad queries to both, the workers' weights and taken keys and each listed
  worker's assignment key; `size` names the targets that also get one message above
  cluster.max_message_mb. Answers the tally `{target: {counter: {kind: n}}}` of what was sent
  (a query counts once its error reply came back; `unanswered` counts the others).
- `{"op": "ghosts", "n": N}`: N liveliness tokens of workers that do not exist, declared
  then undeclared (hello and bye without a worker behind them).
- `{"op": "quit"}`.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
import traceback

from services.common import BLOCK, Keys, open_session, query, setup_logging


def add_arguments(p) -> None:
    p.add_argument("--router", required=True)
    p.add_argument("--run", required=True)
    p.add_argument("--steps", type=int, required=True, help="the run's rollout_steps")
    p.add_argument("--max-bytes", type=int, required=True, help="cluster.max_message_mb in bytes")
    p.add_argument("--max-gates", type=int, default=10, help="env.max_gates")
    p.add_argument("--slots", type=int, default=4, help="slots of a crafted rollout")
    p.add_argument("--lease-ms", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--log-file", default=None)


class Agent:
    def __init__(self, args, log) -> None:
        from agileflight.tracks.io import track_to_dict
        from agileflight.tracks.library import resolve_tracks
        from services.chaos_messages import Context, Factory

        self.args = args
        self.log = log
        self.keys = Keys(args.run)
        self.session = open_session("client", args.router, args.lease_ms, wait_s=60.0)
        self.factory = Factory(args.seed)
        self.ctx = Context(run=args.run, steps=args.steps, max_bytes=args.max_bytes, max_gates=args.max_gates,
                           slots=args.slots, track=track_to_dict(resolve_tracks(["splits"])[0]), keys=self.keys)
        self.publishers: dict[str, object] = {}
        self.last_status: dict | None = None
        self.last_status_t = 0.0

    # ------------------------------------------------------------------ status
    def status(self) -> dict:
        from agileflight.cluster import wire
        from services.status import snapshot

        s = snapshot(self.session, self.args.run, self.args.router, timeout=2.5)
        w = {"version": None, "learner_life": None, "finite": None, "error": None}
        replies = [data for _, data, ok in query(self.session, self.keys.weights, timeout=2.5) if ok]
        if replies:
            data = replies[-1]
            try:
                msg = wire.decode_weights(data)  # checks finiteness and |w| <= 1e6
                w.update(version=msg.version, learner_life=msg.learner_life,
                         finite=True)
                self.ctx.weights = data
                self.ctx.template = {k: tuple(v.shape) for k, v in msg.state["actor"].items()}
            except wire.MessageError as e:
                w.update(finite=e.kind not in ("nonfinite", "range"), error=str(e)[:200])
        s["weights"] = w
        self.last_status, self.last_status_t = s, time.monotonic()
        return s

    def _learner_state(self) -> None:
        L = (self.last_status or {}).get("learner")
        if not L:
            self.ctx.learner_life = None
            return
        self.ctx.learner_life = L.get("learner_life")
        self.ctx.version = int(L.get("version", 0))
        self.ctx.max_policy_lag = int(L.get("max_policy_lag", 0))

    # ------------------------------------------------------------------ flood
    def _put(self, key: str, data: bytes) -> None:
        pub = self.publishers.get(key)
        if pub is None:
            pub = self.publishers[key] = self.session.declare_publisher(key, congestion_control=BLOCK)
        pub.put(data)

    def flood(self, counts: dict, workers: list[str], size: list[str]) -> dict:
        if self.last_status is None or time.monotonic() - self.last_status_t > 3.0:
            self.status()  # the learner's life and version as they are now (stale and future rollouts)
        self._learner_state()
        f, ctx = self.factory, self.ctx
        made = []
        for _ in range(int(counts.get("rollout", 0))):
            made.append(f.rollout(ctx))
        for _ in range(int(counts.get("returns", 0))):
            made.append(f.returns(ctx))
        for _ in range(int(counts.get("hello", 0))):
            made.append(f.hello(ctx))
        for _ in range(int(counts.get("learner_query", 0))):
            made.append(f.learner_query(ctx) if ctx.learner_life is not None else None)
        for _ in range(int(counts.get("tm_query", 0))):
            made.append(f.tm_query(ctx))
        for _ in range(int(counts.get("weights", 0))):
            made.append(f.weights(ctx))
        for _ in range(int(counts.get("taken", 0))):
            made.append(f.taken(ctx))
        for _ in range(int(counts.get("assign", 0))):
            for w in workers:
                made.append(f.assign(ctx, w))
        if "learner" in size:
            made.append(f.rollout(ctx, allow_size=True) if ctx.learner_life is not None else None)
            if made[-1] is not None and made[-1].variant != "size":
                made[-1] = self._force_size(f.rollout, ctx)
        if "task_manager" in size:
            made.append(self._force_size(f.returns, ctx))
            made.append(self._force_size(f.hello, ctx))
        if "workers" in size and ctx.weights is not None:
            made.append(self._force_size(f.weights, ctx))
        tally: dict = {}
        unanswered: dict = {}
        for c in made:
            if c is None:
                continue
            if c.query:
                if not self._query(c):
                    unanswered.setdefault(c.target, {}).setdefault(c.kind, 0)
                    unanswered[c.target][c.kind] += 1
                    continue
            else:
                self._put(c.key, c.payload)
            t = tally.setdefault(c.target, {}).setdefault(c.counter, {})
            t[c.kind] = t.get(c.kind, 0) + 1
        return {"sent": tally, "unanswered": unanswered}

    @staticmethod
    def _force_size(make, ctx):
        for _ in range(200):
            c = make(ctx, allow_size=True)
            if c is not None and c.variant == "size":
                return c
        return None

    def _query(self, c) -> bool:
        """A bad query: True once the service's error reply came back (then it has counted it)."""
        import zenoh

        selector = f"{c.key}?{c.parameters}" if c.parameters else c.key
        kwargs = {"timeout": 10.0, "target": zenoh.QueryTarget.ALL}
        if c.payload is not None:
            kwargs["payload"] = c.payload
        errors = 0
        for reply in self.session.get(selector, **kwargs):
            if reply.ok is None:
                errors += 1
        return errors > 0

    # ------------------------------------------------------------------ ghosts
    def ghosts(self, n: int) -> dict:
        tokens = [self.session.liveliness().declare_token(self.keys.alive("worker", f"chaos-ghost-{i}"))
                  for i in range(n)]
        time.sleep(0.2)
        for t in tokens:
            t.undeclare()
        return {"ghosts": len(tokens)}

    def close(self) -> None:
        for p in self.publishers.values():
            try:
                p.undeclare()
            except Exception:  # noqa: BLE001
                pass
        self.session.close()


def run(args) -> int:
    log = setup_logging("chaos-agent", "INFO", args.log_file)
    agent = Agent(args, log)
    out = sys.stdout
    out.write(json.dumps({"ok": True, "ready": True}) + "\n")
    out.flush()
    try:
        for line in sys.stdin:
            try:
                req = json.loads(line)
                op = req.get("op")
                if op == "quit":
                    break
                if op == "status":
                    reply = agent.status()
                elif op == "flood":
                    reply = agent.flood(req.get("counts", {}), req.get("workers", []), req.get("size", []))
                elif op == "ghosts":
                    reply = agent.ghosts(int(req.get("n", 1)))
                else:
                    reply = {"error": f"unknown op {op!r}"}
                reply["ok"] = "error" not in reply
            except Exception as e:  # noqa: BLE001 - an answer in any case
                log.error("request failed: %s\n%s", e, traceback.format_exc())
                reply = {"ok": False, "error": f"{type(e).__name__}: {e}"}
            out.write(json.dumps(reply) + "\n")
            out.flush()
    finally:
        agent.close()
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m services.chaos_agent", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
