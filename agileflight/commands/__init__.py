"""Command groups of the `agileflight` CLI; each module has `register(subparsers)`."""
from __future__ import annotations

import argparse


def add_passthrough(sub, name: str, help_text: str, func) -> argparse.ArgumentParser:
    """A command whose arguments all go to another parser, imported when it runs (services/):
    `func(args)` gets them as `args.argv`, `--help` included."""
    # A prefix no argument can start with: this parser has no options, so nothing is taken
    # from the command line before it reaches the service's own parser.
    p = sub.add_parser(name, help=help_text, add_help=False, prefix_chars="\0")
    p.add_argument("argv", nargs=argparse.REMAINDER)
    p.set_defaults(func=func)
    return p


def at_least(low: float, kind: type = int):
    """An argparse type: a number >= low (argparse then reports a bad value as a usage error)."""
    def parse(text: str):
        value = kind(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text}")
        return value
    return parse


def end_of_run(run) -> str:
    """The last line of `train` and `distill` (a Trainer or Distiller after train()): where the
    run stands and, when SIGTERM stopped it early, how to go on."""
    latest = run.store.path("latest")
    if run.stopped:
        return (f"stopped (SIGTERM) at {run.env_steps:,} env-steps, checkpoint {latest}; "
                "continue with the same command and --resume")
    return f"done: {run.env_steps:,} env-steps, checkpoint {latest}"
