"""Benchmarks behind `agileflight bench ...`; each module has `run(args) -> list[dict]`."""
