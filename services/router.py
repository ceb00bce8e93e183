"""The router: a Zenoh session in router mode that every other process connects to.

    python -m services.router [--listen tcp/127.0.0.1:7447] [--zenoh-config deploy/router.json5]

It routes only; it knows no run. It listens on one explicit endpoint with multicast scouting
off. SIGTERM or SIGINT closes it.
"""
from __future__ import annotations

import argparse
import sys

from agileflight.cluster.config import DEFAULT_ROUTER
from services.common import Stop, open_session, setup_logging

DEFAULT_LISTEN = DEFAULT_ROUTER
DESCRIPTION = "A Zenoh session in router mode (multicast scouting off) that every service connects to."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--listen", default=DEFAULT_LISTEN, help=f"endpoint to listen on (default: {DEFAULT_LISTEN})")
    p.add_argument("--zenoh-config", default="", help="json5 file with more Zenoh settings (TLS, auth, ACL): see deploy/")
    p.add_argument("--lease-ms", type=int, default=5000, help="link lease: silent peers are dropped after this (ms)")
    p.add_argument("--log-file", default=None)
    p.add_argument("--log-level", default="INFO")


def run(args) -> int:
    log = setup_logging("router", args.log_level, args.log_file)
    stop = Stop().install()
    try:
        session = open_session("router", args.listen, args.lease_ms, args.zenoh_config)
    except ConnectionError as e:
        log.error("%s (is another router already listening there?)", e)
        return 1
    log.info("router %s listening on %s", session.zid(), args.listen)
    print(f"router listening on {args.listen}", flush=True)
    try:
        while not stop.wait(0.5):
            pass
    finally:
        session.close()
        log.info("router closed")
    return 0


def main(argv: list[str] | None = None, prog: str = "python -m services.router") -> int:
    from services.common import service_main

    return service_main("services.router", DESCRIPTION, add_arguments, run, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
