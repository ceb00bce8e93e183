"""`agileflight bench sim|tracks|train|cluster|chaos|export|render`: speed (chaos: faults), as a table or JSON."""
from __future__ import annotations

import importlib
import json

from agileflight.commands import add_passthrough


def _run(args) -> int:
    mod = importlib.import_module(f"agileflight.bench.{args.what}")
    rows = mod.run(args)
    if args.json:
        print(json.dumps(rows))
    return 0


def _cluster(args) -> int:
    # It starts the services, so it lives in services/ and is imported only when it runs.
    return importlib.import_module("services.bench_cluster").main(args.argv, prog="agileflight bench cluster")


def _chaos(args) -> int:
    # It starts, kills and floods the services, so it lives in services/ too.
    return importlib.import_module("services.bench_chaos").main(args.argv, prog="agileflight bench chaos")


def register(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks: sim, tracks, train, cluster, chaos, export, render")
    bsub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    for name in ("sim", "tracks", "train", "cluster", "export", "render"):
        if name == "cluster":
            add_passthrough(bsub, name, "Cluster speed: env-steps/s the learner consumes with 1 and 2 workers, "
                            "beside the in-process trainer.", _cluster)
            add_passthrough(bsub, "chaos", "A tiny cluster trains while workers, the learner and the task manager "
                            "are killed, stopped and flooded with malformed messages; checks the invariants.", _chaos)
            continue
        try:
            mod = importlib.import_module(f"agileflight.bench.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"agileflight.bench.{name}":
                continue
            raise
        bp = bsub.add_parser(name, help=mod.__doc__.strip().splitlines()[0] if mod.__doc__ else name)
        mod.add_arguments(bp)
        bp.add_argument("--json", action="store_true", help="print one JSON document instead of a table")
        bp.set_defaults(func=_run)
