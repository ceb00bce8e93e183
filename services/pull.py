"""`agileflight pull`: fetch a checkpoint from the running learner over Zenoh.

Queries `agileflight/R/learner/checkpoint?which=latest|best|<version>`, checks the reply,
writes it atomically to --out and checks that it loads (the in-process trainer's format:
`agileflight eval --checkpoint FILE` evaluates it).
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from services.common import Keys, query
from services.status import EXIT_NO_CLUSTER, add_query_arguments, open_run

DESCRIPTION = "Fetch the latest (default), best or a given version's checkpoint over Zenoh."


def add_arguments(p) -> None:
    add_query_arguments(p)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--best", action="store_true", help="the best by the training metric")
    g.add_argument("--best-val", action="store_true",
                   help="the best on the validation set (with validation.every in the run's config)")
    g.add_argument("--version", type=int, help="the checkpoint of this policy version (one of the kept ones)")
    p.add_argument("--out", required=True, help="file to write")


def run(args) -> int:
    from agileflight.cluster import wire

    which = ("best" if args.best else "best_val" if args.best_val else
             str(args.version) if args.version is not None else "latest")
    opened = open_run(args)
    if opened is None:
        return EXIT_NO_CLUSTER
    session, run_name = opened
    try:
        replies = query(session, f"{Keys(run_name).learner_checkpoint}?which={which}", timeout=max(args.timeout, 30.0))
    finally:
        session.close()
    if not replies:
        print(f"error: the learner of run {run_name} did not answer at {args.router}", file=sys.stderr)
        return EXIT_NO_CLUSTER
    _, data, ok = replies[0]
    if not ok:
        print(f"error: the learner cannot give {which}: {wire.decode_error(data)}", file=sys.stderr)
        return 1
    try:
        version, _, metric, blob = wire.decode_checkpoint(data, wire.Limits(max_bytes=4 << 30))
    except wire.MessageError as e:
        print(f"error: bad checkpoint reply: {e}", file=sys.stderr)
        return 1
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(blob)
            f.flush()
            os.fsync(f.fileno())
        from agileflight.rl.checkpoint import load_checkpoint

        ckpt = load_checkpoint(tmp)
        os.replace(tmp, out)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, ValueError):
            print(f"error: the pulled checkpoint does not load: {e}", file=sys.stderr)
            return 1
        raise
    extra = f", metric {metric:.4g}" if metric is not None else ""
    print(f"{out}: run {run_name}, {which} checkpoint, version {version}, {int(ckpt.get('env_steps', 0)):,} env-steps"
          f"{extra} ({len(blob) / 1e6:.2f} MB)")
    return 0


def main(argv: list[str] | None = None, prog: str = "python -m services.pull") -> int:
    from services.common import service_main

    return service_main("services.pull", DESCRIPTION, add_arguments, run, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
