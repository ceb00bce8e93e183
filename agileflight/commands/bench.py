"""`agileflight bench sim|tracks|train|cluster`: speed, printed as a table or JSON."""
from __future__ import annotations

import importlib
import json


def _run(args) -> int:
    mod = importlib.import_module(f"agileflight.bench.{args.what}")
    rows = mod.run(args)
    if args.json:
        print(json.dumps(rows if isinstance(rows, list) else rows, indent=None))
    return 0


def register(sub) -> None:
    p = sub.add_parser("bench", help="benchmarks: sim, tracks, train, cluster")
    bsub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    for name in ("sim", "tracks", "train", "cluster"):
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
