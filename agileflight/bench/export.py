"""Export latency: one observation in, one action out, eager torch vs TorchScript vs ONNX Runtime.

On one CPU thread, as a flight computer would run the policy once per control step. Each
call starts from a numpy observation and ends with a numpy action, so conversions count.
Observations are recorded from a short flight of the policy itself, cycled through.
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

DEFAULT_CHECKPOINT = "models/generalist_state_spline/model.pt"


def _count(low: int):
    def parse(text: str) -> int:
        value = int(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text}")
        return value
    return parse


def add_arguments(p) -> None:
    p.add_argument("--checkpoint", default=DEFAULT_CHECKPOINT,
                   help=f"the checkpoint to export and time (default {DEFAULT_CHECKPOINT})")
    p.add_argument("--calls", type=_count(1), default=5000, help="timed calls per backend (default 5000)")
    p.add_argument("--warmup", type=_count(0), default=500, help="untimed calls first (default 500)")
    p.add_argument("--threads", type=_count(1), default=1, help="CPU threads for torch and ONNX Runtime (default 1)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def recorded_observations(policy, count: int = 64) -> np.ndarray:
    """[count, 40] float32 observations of one flight on SplitS, jittered starts."""
    from agileflight.envs.racing import RacingEnv
    from agileflight.eval.evaluate import evaluation_env_config
    from agileflight.tracks.library import resolve_tracks

    env = RacingEnv(evaluation_env_config(policy.env_cfg, count, (0.8, 0.8, 0.6), compile=False),
                    resolve_tracks(["splits"]), seed=0)
    obs, rows = env.reset(training=False), []
    for _ in range(count):
        rows.append(obs[0].clone())
        obs, *_ = env.step(policy.ppo.act(obs, deterministic=True)[0])
    return np.stack([r.numpy() for r in rows]).astype(np.float32)


def time_calls(run: Callable[[np.ndarray], np.ndarray], observations: np.ndarray, calls: int, warmup: int,
               tick: Callable[[int], None] | None = None) -> list[float]:
    """Seconds per call of run(obs[None]) over `calls` calls after `warmup` untimed ones."""
    batches = [o[None].copy() for o in observations]
    for i in range(warmup):
        run(batches[i % len(batches)])
    out = []
    for i in range(calls):
        x = batches[i % len(batches)]
        t0 = time.perf_counter_ns()
        run(x)
        out.append((time.perf_counter_ns() - t0) * 1e-9)
        if tick is not None and i % 100 == 99:
            tick(100)
    return out


def summarize(name: str, seconds: list[float], period_s: float) -> dict:
    s = np.asarray(seconds)
    p99 = float(np.percentile(s, 99))
    return {"backend": name, "calls": len(s), "median_us": statistics.median(s) * 1e6, "p99_us": p99 * 1e6,
            "max_us": float(s.max()) * 1e6, "control_period_ms": period_s * 1e3,
            "margin_ms": (period_s - p99) * 1e3, "p99_share_of_period": p99 / period_s}


def run(args) -> list[dict]:
    import torch

    from agileflight.eval.evaluate import load_policy
    from agileflight.export.formats import eager_runner, export_onnx, export_torchscript, load_onnx, load_torchscript
    from agileflight.export.policy import DeployedPolicy
    from agileflight.progress import progress

    torch.set_num_threads(args.threads)
    policy = load_policy(args.checkpoint)
    period = policy.env_cfg.sim.control_dt
    module = DeployedPolicy.from_ppo(policy.ppo)
    rows = []
    with tempfile.TemporaryDirectory() as tmp, progress(args.quiet or args.json) as bar:
        task = bar.add_task("exporting", total=None)
        obs = recorded_observations(policy)
        backends = {
            "eager torch": eager_runner(module),
            "TorchScript": load_torchscript(export_torchscript(module, Path(tmp) / "policy.ts")),
            "ONNX Runtime": load_onnx(export_onnx(module, Path(tmp) / "policy.onnx"), threads=args.threads),
        }
        bar.update(task, total=len(backends) * args.calls, completed=0)
        for name, fn in backends.items():
            bar.update(task, description=f"timing {name}")
            rows.append(summarize(name, time_calls(fn, obs, args.calls, args.warmup,
                                                   lambda n: bar.advance(task, n)), period))
    meta = {"threads": args.threads, "torch": torch.__version__, "checkpoint": args.checkpoint}
    for r in rows:
        r.update(meta)
    if not args.json:
        _print(rows)
    return rows


def _print(rows: list[dict]) -> None:
    from rich.console import Console
    from rich.table import Table

    r0 = rows[0]
    table = Table(title=f"single-observation latency: {r0['threads']} CPU thread, {r0['calls']} calls each",
                  caption="margin: control period minus the p99 latency")
    table.add_column("backend", no_wrap=True)
    for col in ("median µs", "p99 µs", "period ms", "margin ms", "p99/period"):
        table.add_column(col, justify="right", no_wrap=True)
    for r in rows:
        table.add_row(r["backend"], f"{r['median_us']:.1f}", f"{r['p99_us']:.1f}", f"{r['control_period_ms']:g}",
                      f"{r['margin_ms']:.2f}", f"{r['p99_share_of_period']:.2%}")
    Console().print(table)
