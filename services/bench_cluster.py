"""Cluster speed: env-steps/s the learner consumes with 1, 2 (or more) workers, beside the in-process trainer.

    agileflight bench cluster [--workers 1 2] [--lags 0 1] [--worker-cpu FRACTION] [key=value ...] [--json]
    python -m services.bench_cluster ...   (the same)

Every measurement runs fresh processes on this machine, one after the other, interleaved
over the repeats (so that a background load hits all alike): the in-process trainer
(`agileflight train`, the same config) and clusters of router + learner + task manager +
W workers on a free loopback port. A rate is (env-steps at the last update - at the end of
the warm-up) / (time between those updates), from metrics.jsonl (for a cluster the warm-up
starts at the first update that every worker fed); the median over repeats is reported. Cluster rows also give the rollout and weights message sizes, the
publish-to-receive latency of rollouts (worker put -> learner callback, median and p90),
the learner's share of time in updates, decoding and publishing, and the workers' collect
and wait times per rollout: where the time goes.

With --worker-cpu F every worker runs in a cgroup of its own capped at F of one core
(services/cpucap.py), so that W workers on this machine behave like W small machines and
collection is the bound; with --worker-pace S every worker emulates a machine that takes S
seconds per rollout (it collects at this machine's speed, then waits out the rest of S), a
machine of fixed speed whatever the others do. Each cluster row then also gives the ideal
rate, W x the 1-worker rate of the same lag (when 1 is among --workers), and the efficiency,
measured / ideal.

It lives in services/ because it starts the services; `agileflight bench cluster` imports it
only when it runs.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from services.processes import service_env, start_module, stop_processes

if TYPE_CHECKING:
    from services.cpucap import CpuCap

DEFAULT_CONFIG = "configs/experiments/generalist_state.yaml"
DEFAULT_OVERRIDES = ["num_envs=256"]


def add_arguments(p) -> None:
    p.add_argument("--config", default=DEFAULT_CONFIG, help=f"experiment YAML (default: {DEFAULT_CONFIG})")
    p.add_argument("overrides", nargs="*", help=f"key=value overrides (default: {' '.join(DEFAULT_OVERRIDES)})")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                   help="cluster sizes to measure, e.g. 1 2 4 8; each must divide num_envs (default: 1 2)")
    p.add_argument("--worker-cpu", type=fraction, metavar="FRACTION",
                   help="cap every worker at this share of one core (e.g. 0.15, 15%% of a core) with a cgroup of its "
                   "own, to emulate one small machine per worker (default: no cap; needs root)")
    p.add_argument("--cpu-period-ms", type=float, default=100.0, metavar="MS",
                   help="the CFS period over which --worker-cpu is accounted (default: 100, the kernel's): a capped "
                   "worker that spent its share waits for the next period, so a shorter one stalls it less at a time")
    p.add_argument("--worker-pace", type=float, default=0.0, metavar="S",
                   help="every worker emulates a machine that takes S seconds per rollout: it collects, then waits "
                   "out the rest of S before publishing (default: 0, off); a rollout that took longer is counted "
                   "in the row's pace_overruns")
    p.add_argument("--envs-per-worker", type=int, default=0, metavar="N",
                   help="give every worker N slots and the run W x N of them, as adding machines does (default: 0, "
                   "num_envs split over the W workers)")
    p.add_argument("--lags", type=int, nargs="+", default=[0, 1],
                   help="max_policy_lag values (default: 0, synchronous, the cluster's default, and 1)")
    p.add_argument("--iterations", type=int, default=6, help="timed updates per measurement (default: 6)")
    p.add_argument("--warmup", type=int, default=2, help="updates before timing starts (default: 2)")
    p.add_argument("--repeats", type=int, default=3, help="repeats; the median is reported (default: 3)")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds one measurement may take (default: 300)")
    p.add_argument("--no-inprocess", action="store_true", help="skip the in-process trainer")
    p.add_argument("--learner-threads", type=int, nargs="+", default=[0],
                   help="torch threads of the cluster's learner (default: 0, as `make up` chooses: all cores when "
                   "synchronous, else the cores the workers leave)")
    p.add_argument("--worker-nice", type=int, default=5, help="niceness added to workers (default: 5, as `make up`)")
    p.add_argument("--inprocess-threads", type=int, nargs="+", default=[0],
                   help="torch threads of the in-process trainer (default: 0, the config's threads: 0 = all cores)")
    p.add_argument("--keep", help="keep the runs and logs in this folder")
    p.add_argument("--learner-env", nargs="+", default=[], metavar="KEY=VALUE",
                   help="environment variables of the learner alone, e.g. OMP_WAIT_POLICY=ACTIVE GOMP_SPINCOUNT=100000 "
                   "(after --omp-wait-policy)")
    p.add_argument("--omp-wait-policy", default="",
                   help="OMP_WAIT_POLICY for every measured process, the trainer included (default: '', the "
                   "environment as it is: the trainer as users run it; the services set PASSIVE themselves)")


_OMP_POLICY = [""]  # set by run() from --omp-wait-policy


def fraction(text: str) -> float:
    """--worker-cpu's value: a share of one core, > 0 (above 1: several cores)."""
    import argparse

    from services.cpucap import MIN_QUOTA_US, PERIOD_US

    least = MIN_QUOTA_US / PERIOD_US  # the kernel's shortest quota
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= least:  # also NaN
        raise argparse.ArgumentTypeError(f"a share of one core of at least {least:g} is needed, got {text!r}")
    return value


def check_workers(workers: list[int], num_envs: int) -> None:
    """Every cluster size positive and splitting num_envs evenly (each worker gets num_envs / W slots)."""
    bad = [w for w in workers if w < 1 or num_envs % w]
    if bad:
        raise ValueError(f"--workers {' '.join(map(str, workers))}: num_envs={num_envs} does not split evenly over "
                         f"{', '.join(map(str, bad))} worker(s); pick sizes that divide num_envs (or set num_envs=...)")


def add_ideal(rows: list[dict]) -> None:
    """Cluster rows get ideal_env_steps_per_s (W x the 1-worker rate at the same lag and
    --learner-threads value, linear scale-out) and efficiency (measured / ideal); None without
    such a 1-worker row. (The value asked, not the threads chosen: 0 gives W-dependent threads.)"""
    one = {(r["max_policy_lag"], r["learner_threads_arg"]): r["env_steps_per_s"]
           for r in rows if r["mode"] == "cluster" and r["workers"] == 1}
    for r in rows:
        if r["mode"] != "cluster":
            continue
        base = one.get((r["max_policy_lag"], r["learner_threads_arg"]))
        r["ideal_env_steps_per_s"] = base * r["workers"] if base else None
        r["efficiency"] = r["env_steps_per_s"] / r["ideal_env_steps_per_s"] if base else None


def _close_caps(caps: list[CpuCap]) -> None:
    """Close every cap; a failure is said, not raised (teardown must not hide the measurement's error)."""
    for cap in caps:
        try:
            cap.close()
        except OSError as e:
            print(f"bench cluster: warning: {e}", file=sys.stderr, flush=True)


def _env(threads: int | None = None, extra: dict | None = None) -> dict:
    """A measured process's environment (the checkout importable, --omp-wait-policy applied, then `extra`)."""
    return service_env(threads, importable=True, **({"OMP_WAIT_POLICY": _OMP_POLICY[0]} if _OMP_POLICY[0] else {}),
                       **(extra or {}))


def sized(overrides: list[str], workers: int, envs_per_worker: int) -> list[str]:
    """The overrides for W workers: with --envs-per-worker N the run has W x N slots."""
    return [*overrides, f"num_envs={workers * envs_per_worker}"] if envs_per_worker else list(overrides)


def key_values(items: list[str]) -> dict[str, str]:
    """--learner-env's KEY=VALUE items."""
    out = {}
    for item in items:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise ValueError(f"--learner-env {item!r}: expected KEY=VALUE")
        out[key] = value
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _metrics(path: Path) -> list[dict]:
    if not path.exists():
        return []
    out = []
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line being written
    return out


def _rate(lines: list[dict], warmup: int, time_key: str) -> float:
    a, b = lines[warmup - 1] if warmup else {"env_steps": 0, time_key: lines[0][time_key]}, lines[-1]
    return (b["env_steps"] - a["env_steps"]) / max(b[time_key] - a[time_key], 1e-9)


def measure_inprocess(config: str, overrides: list[str], iterations: int, warmup: int, base: Path, timeout: float) -> dict:
    from agileflight.training.config import load_train_config

    cfg = load_train_config(config, overrides)
    n = warmup + iterations
    runs = base / "runs"
    over = [*overrides, "run=bench_inprocess", f"total_env_steps={n * cfg.num_envs * cfg.rollout_steps}",
            "log_every_s=0", "checkpoint_every=1000000"]
    p = start_module("agileflight.cli", ["train", config, *over, "--runs-dir", str(runs)], log=base / "inprocess.log",
                     append=False, env=_env())
    try:
        p.wait(timeout=timeout)
    finally:
        stop_processes([p], grace_s=20.0)
    lines = _metrics(runs / "bench_inprocess" / "metrics.jsonl")
    if p.returncode != 0 or len(lines) < n:
        raise RuntimeError(f"in-process trainer failed (rc {p.returncode}); see {base / 'inprocess.log'}")
    lines = lines[:n]
    return {"env_steps_per_s": _rate(lines, warmup, "time"),
            "collect_frac": statistics.mean(x["collect_frac"] for x in lines[warmup:]),
            "threads": cfg.threads or os.cpu_count()}


def _status(endpoint: str, run: str) -> dict | None:
    r = subprocess.run([sys.executable, "-m", "agileflight.cli", "status", "--json", "--router", endpoint, "--run", run,
                        "--timeout", "3"], capture_output=True, text=True, env=_env(), timeout=60)
    return json.loads(r.stdout) if r.returncode == 0 else None


def measure_cluster(config: str, overrides: list[str], workers: int, lag: int, iterations: int, warmup: int,
                    base: Path, timeout: float, learner_threads: int = 0, worker_nice: int = 5,
                    worker_cpu: float | None = None, envs_per_worker: int = 0,
                    learner_env: dict | None = None, cpu_period_us: int = 100_000, worker_pace: float = 0.0) -> dict:
    from agileflight.cluster.run_config import load_cluster_run_config

    run = f"bench_w{workers}_lag{lag}_t{learner_threads}"
    over = [*sized(overrides, workers, envs_per_worker), f"run={run}", "checkpoint_every=1000000",
            f"cluster.max_policy_lag={lag}"]
    cfg = load_cluster_run_config(config, over)
    lt = learner_threads or cfg.cluster.local_learner_threads(cfg.threads, workers)  # 0: as `make up` does
    over.append(f"cluster.learner_threads={lt}")
    envs = max(1, cfg.num_envs // workers)
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    runs, logs = base / "runs", base / f"logs_{run}"
    logs.mkdir(parents=True, exist_ok=True)
    procs, caps = [], []

    def start(name, module, *argv, threads=None, extra=None):
        procs.append(start_module(module, argv, log=logs / f"{name}.log", append=False, env=_env(threads, extra)))

    common = ["--config", config, *over, "--router", endpoint, "--runs-dir", str(runs)]
    n = warmup + iterations
    try:
        start("router", "services.router", "--listen", endpoint)
        start("learner", "services.learner", *common, extra=learner_env)
        start("task-manager", "services.task_manager", *common, threads=1)
        for i in range(workers):
            if worker_cpu:
                from services.cpucap import CpuCap

                caps.append(CpuCap(worker_cpu, cpu_period_us))  # before the start: a cap that cannot be made starts nothing
            start(f"worker-{i}", "services.worker", "--router", endpoint, "--run", run, "--envs", str(envs),
                  "--id", f"bench-{i}", "--nice", str(worker_nice), "--pace-s", str(worker_pace), threads=1)
        worker_procs = procs[-workers:]
        metrics = runs / run / "metrics.jsonl"
        end = time.monotonic() + timeout
        capped = False

        def window():
            """The timed updates: after the first one that all workers fed, and `warmup` more."""
            nonlocal capped
            lines = _metrics(metrics)
            full = next((i for i, x in enumerate(lines) if x["workers"] >= workers), None)
            if full is not None and caps and not capped:
                # capped once every worker runs: a machine's start-up (imports, compiling the
                # simulator) is not what is measured, and under a 10 % cap it takes minutes
                for cap, proc in zip(caps, worker_procs):
                    cap.add(proc.pid)  # its threads and any children follow it
                capped = True
                return None
            if full is None or len(lines) < full + 1 + warmup + iterations:
                return None
            start = full + warmup  # the rate is measured from the end of this update
            return lines[start:start + iterations + 1]
        while (lines := window()) is None:
            if time.monotonic() > end or any(p.poll() is not None for p in procs):
                raise RuntimeError(f"cluster with {workers} workers did not make {n} updates fed by all "
                                   f"workers; see {logs}")
            time.sleep(0.5)
        status = _status(endpoint, run) or {}
    finally:
        try:
            stop_processes(procs, grace_s=20.0)
        finally:
            _close_caps(caps)  # after the processes: nothing left to move out
    learner = status.get("learner") or {}
    timed = lines[1:]
    wall = lines[-1]["time"] - lines[0]["time"]
    busy = learner.get("time_s") or {}
    uptime = learner.get("uptime_s") or 1.0
    timings = [worker["timing"] for worker in status.get("workers", []) if worker.get("timing")]
    collect = [timing.get("collect_s") for timing in timings]
    wait = [timing.get("wait_s") for timing in timings]
    paced = [timing["pace_wait_s"] for timing in timings if "pace_wait_s" in timing]
    return {
        "env_steps_per_s": (lines[-1]["env_steps"] - lines[0]["env_steps"]) / max(wall, 1e-9),
        "workers_per_update": statistics.mean(x["workers"] for x in timed),
        "update_s": statistics.median(x["update_s"] for x in timed),
        "update_frac": sum(x["update_s"] for x in timed) / max(wall, 1e-9),
        "decode_frac": busy.get("decode", 0.0) / uptime, "publish_frac": busy.get("publish", 0.0) / uptime,
        "rollout_bytes": learner.get("rollout_bytes"),
        "latency_ms_median": (learner.get("latency_ms") or {}).get("median"),
        "latency_ms_p90": (learner.get("latency_ms") or {}).get("p90"),
        "lag_histogram": learner.get("lag_histogram"),
        "dropped": learner.get("dropped"),
        "worker_collect_s": statistics.median(collect) if collect else None,
        "worker_wait_s": statistics.median(wait) if wait else None,
        "envs_per_worker": envs,
        "num_envs": cfg.num_envs,
        "learner_threads": lt,
        "worker_cpu": worker_cpu,
        "cpu_period_ms": cpu_period_us / 1000 if worker_cpu else None,
        "worker_pace_s": worker_pace or None,
        "pace_wait_s": statistics.median(paced) if paced else None,
        "pace_overruns": sum(int(timing.get("pace_overruns", 0)) for timing in timings) if worker_pace else None,
    }


def codec_figures(config: str, overrides: list[str], workers: int) -> dict:
    """Encode/decode time and sizes of one worker's rollout and of a weights message, here."""
    import torch

    from agileflight.cluster import wire
    from agileflight.envs.observation import obs_dim
    from agileflight.rl.ppo import PPO, Rollout
    from agileflight.training.config import load_train_config

    cfg = load_train_config(config, overrides)
    T, N, D = cfg.rollout_steps, max(1, cfg.num_envs // workers), obs_dim(cfg.env.gates_observed)
    z = torch.zeros(T, N, dtype=torch.bool)
    r = Rollout(torch.randn(T, N, D), torch.randn(T, N, 4), torch.randn(T, N), torch.randn(T, N), z, z.clone(),
                torch.randn(N, D), torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                torch.zeros(0, D), 1)
    t0 = time.perf_counter()
    for _ in range(5):
        data = wire.encode_rollout(r, "w", 0, "e", list(range(N)), [0] * N)
    t1 = time.perf_counter()
    for _ in range(5):
        wire.decode_rollout(data, wire.Limits(steps=T))
    t2 = time.perf_counter()
    ppo = PPO(D, 4, cfg.ppo)
    weights = wire.encode_weights(ppo.policy_state(), "e")
    return {"rollout_bytes": len(data), "encode_ms": (t1 - t0) / 5 * 1e3, "decode_ms": (t2 - t1) / 5 * 1e3,
            "weights_bytes": len(weights)}


def run(args) -> list[dict]:
    from agileflight.cluster.run_config import load_cluster_run_config

    overrides = list(args.overrides) or list(DEFAULT_OVERRIDES)
    _OMP_POLICY[0] = args.omp_wait_policy
    # SIGTERM unwinds like Ctrl-C, so that the services a measurement started are stopped
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    cfg = load_cluster_run_config(args.config, overrides)  # the cluster's reading: bad cluster.* overrides fail here
    try:
        if args.envs_per_worker < 0:
            raise ValueError(f"--envs-per-worker {args.envs_per_worker}: must be >= 1 (0: split num_envs)")
        if not args.envs_per_worker:
            check_workers(args.workers, cfg.num_envs)
        learner_env = key_values(args.learner_env)
        if not args.worker_pace >= 0.0:
            raise ValueError(f"--worker-pace {args.worker_pace}: must be >= 0 seconds (0: off)")
        if args.worker_pace and args.worker_cpu:
            raise ValueError("--worker-pace and --worker-cpu are two ways to emulate worker machines: pick one")
    except ValueError as e:
        raise SystemExit(f"bench cluster: {e}") from None
    period_us = round(args.cpu_period_ms * 1000)
    if args.worker_cpu:
        from services.cpucap import available, check

        try:
            check(args.worker_cpu, period_us)  # CpuCap's own check, before anything starts
        except ValueError as e:
            raise SystemExit(f"bench cluster: --worker-cpu {args.worker_cpu:g} --cpu-period-ms {args.cpu_period_ms:g}: "
                             f"{e}") from None
        if (why := available()) is not None:
            raise SystemExit(f"bench cluster: --worker-cpu {args.worker_cpu:g}: {why}")
    keep = Path(args.keep) if args.keep else None
    tmp = tempfile.TemporaryDirectory(prefix="bench-cluster-") if keep is None else None
    base = keep or Path(tmp.name)
    base.mkdir(parents=True, exist_ok=True)
    say = (lambda *a: None) if args.json else (lambda *a: print(*a, flush=True))
    envs = (f"{args.envs_per_worker} envs per worker" if args.envs_per_worker else f"{cfg.num_envs} envs")
    # with --envs-per-worker the cluster runs' num_envs is W x N, whatever the overrides say
    shown = [o for o in overrides if not (args.envs_per_worker and o.startswith("num_envs="))]
    say(f"bench cluster: {args.config} {' '.join(shown)}: {envs} x {cfg.rollout_steps} steps, "
        f"{cfg.ppo.epochs} epochs; {args.warmup} + {args.iterations} updates, {args.repeats} repeats, {os.cpu_count()} cores, "
        f"OMP_WAIT_POLICY={args.omp_wait_policy or os.environ.get('OMP_WAIT_POLICY', '(unset)')}"
        + (f"; each worker capped at {args.worker_cpu:g} of a core per {args.cpu_period_ms:g} ms" if args.worker_cpu else "")
        + (f"; each worker paced to {args.worker_pace:g} s per rollout" if args.worker_pace else "")
        + (f"; learner with {' '.join(args.learner_env)}" if args.learner_env else ""))
    results: dict[tuple, list[dict]] = {}  # (mode, workers, max_policy_lag, threads) -> repeats
    from agileflight.progress import progress

    per_repeat = (0 if args.no_inprocess else len(args.inprocess_threads)) + \
        len(args.lags) * len(args.learner_threads) * len(args.workers)
    bar = progress()  # on stderr, only when it is a terminal
    task = bar.add_task("measurements", total=args.repeats * per_repeat)
    try:
        bar.start()
        for rep in range(args.repeats):
            for threads in ([] if args.no_inprocess else args.inprocess_threads):
                folder = base / f"inprocess_{rep}_t{threads}"
                folder.mkdir(parents=True, exist_ok=True)
                over = overrides + ([f"threads={threads}"] if threads else [])
                r = measure_inprocess(args.config, over, args.iterations, args.warmup, folder, args.timeout)
                results.setdefault(("in-process", 0, None, threads), []).append(r)
                say(f"  repeat {rep}: in-process, {r['threads']} threads {r['env_steps_per_s']:>9,.0f} env-steps/s")
                bar.advance(task)
            for lag in args.lags:
                for lt in args.learner_threads:
                    for workers in args.workers:
                        r = measure_cluster(args.config, overrides, workers, lag, args.iterations, args.warmup,
                                            base / f"cluster_{rep}", args.timeout, lt, args.worker_nice,
                                            args.worker_cpu, args.envs_per_worker, learner_env, period_us,
                                            args.worker_pace)
                        results.setdefault(("cluster", workers, lag, lt), []).append(r)
                        say(f"  repeat {rep}: cluster {workers} worker{'s' if workers > 1 else ' '} lag {lag}, learner "
                            f"{r['learner_threads']} threads {r['env_steps_per_s']:>9,.0f} env-steps/s")
                        bar.advance(task)
    finally:
        bar.stop()
        if tmp is not None:
            tmp.cleanup()
    rows = []
    base_rate = None
    for (mode, workers, lag, threads), rs in results.items():
        rate = statistics.median(r["env_steps_per_s"] for r in rs)
        row = {"mode": mode, "workers": workers, "max_policy_lag": lag,
               "num_envs": rs[0].get("num_envs", cfg.num_envs), "rollout_steps": cfg.rollout_steps, "env_steps_per_s": rate,
               "repeats": [r["env_steps_per_s"] for r in rs]}
        if mode == "in-process":
            if threads == args.inprocess_threads[0]:
                base_rate = rate  # the reference: the first threads setting (default: the config's)
            row.update(collect_frac=statistics.median(r["collect_frac"] for r in rs), threads=rs[0]["threads"])
        else:
            for k in ("update_s", "update_frac", "decode_frac", "publish_frac", "rollout_bytes", "latency_ms_median",
                      "latency_ms_p90", "worker_collect_s", "worker_wait_s", "workers_per_update", "pace_wait_s"):
                vals = [r[k] for r in rs if r.get(k) is not None]
                row[k] = statistics.median(vals) if vals else None
            row["envs_per_worker"] = rs[0]["envs_per_worker"]
            # the learner's own limit: the batch over one update's time (samples/s it could consume)
            row["update_samples_per_s"] = (row["num_envs"] * cfg.rollout_steps / row["update_s"]
                                           if row.get("update_s") else None)
            row["learner_threads"] = rs[0]["learner_threads"]
            row["learner_threads_arg"] = threads  # the --learner-threads value (0: as `make up` chooses)
            row["worker_cpu"] = rs[0]["worker_cpu"]  # the cap of each worker, cores (None: uncapped)
            row["cpu_period_ms"] = rs[0]["cpu_period_ms"]  # the period it is accounted over
            row["worker_pace_s"] = rs[0]["worker_pace_s"]  # seconds per rollout of each emulated machine
            # rollouts slower than the pace (over all repeats): the emulation held where this is 0
            row["pace_overruns"] = sum(r["pace_overruns"] for r in rs) if args.worker_pace else None
            # what the paced workers offer: W x (slots x steps) / pace
            row["offered_env_steps_per_s"] = (row["num_envs"] * cfg.rollout_steps / args.worker_pace
                                              if args.worker_pace else None)
            row["learner_env"] = list(args.learner_env)
            row["lag_histogram"] = rs[-1]["lag_histogram"]
            row["dropped"] = rs[-1]["dropped"]
        rows.append(row)
    for row in rows:
        row["vs_in_process"] = row["env_steps_per_s"] / base_rate if base_rate else None
    add_ideal(rows)
    big = max(args.workers)
    codec = codec_figures(args.config, sized(overrides, big, args.envs_per_worker), big)
    rows.append({"mode": "codec", "workers": max(args.workers), **codec})
    if not args.json:
        print(f"\n{'':34}{'env-steps/s':>12} {'vs in-proc':>10} {'ideal':>9} {'effic.':>6} {'cpu/w':>5} "
              f"{'update':>7} {'upd. lim':>9} {'collect s':>9} {'wait s':>7} {'latency ms':>11} {'rollout MB':>10}")
        for r in rows:
            if r["mode"] == "codec":
                continue
            name = (f"in-process, {r['threads']} threads" if r["mode"] == "in-process"
                    else f"cluster {r['workers']}w lag {r['max_policy_lag']}, learner {r['learner_threads']}t")
            f = lambda v, fmt: "-" if v is None else fmt.format(v)  # noqa: E731
            print(f"{name:34}{r['env_steps_per_s']:>12,.0f} {f(r['vs_in_process'], '{:.2f}x'):>10} "
                  f"{f(r.get('ideal_env_steps_per_s'), '{:,.0f}'):>9} {f(r.get('efficiency'), '{:.0%}'):>6} "
                  f"{f(r.get('worker_cpu'), '{:g}'):>5} {f(r.get('update_frac'), '{:.0%}'):>7} "
                  f"{f(r.get('update_samples_per_s'), '{:,.0f}'):>9} "
                  f"{f(r.get('worker_collect_s'), '{:.2f}'):>9} "
                  f"{f(r.get('worker_wait_s'), '{:.2f}'):>7} {f(r.get('latency_ms_median'), '{:.1f}'):>11} "
                  f"{f(r.get('rollout_bytes') and r['rollout_bytes'] / 1e6, '{:.2f}'):>10}")
        print(f"codec ({max(args.workers)} workers' rollout): {codec['rollout_bytes'] / 1e6:.2f} MB, encode "
              f"{codec['encode_ms']:.1f} ms, decode + validate {codec['decode_ms']:.1f} ms; weights "
              f"{codec['weights_bytes'] / 1e3:.0f} kB")
        if args.worker_pace:
            over = sum(r["pace_overruns"] for r in rows if r.get("pace_overruns"))
            print(f"workers paced to {args.worker_pace:g} s per rollout: {over} rollout(s) took longer (0: the "
                  "emulated machines kept their speed)")
    return rows


def main(argv: list[str] | None = None, prog: str = "python -m services.bench_cluster") -> int:
    """`agileflight bench cluster`: the table, or with --json the rows as one JSON document."""
    import argparse

    p = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    add_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON document instead of a table")
    p.add_argument("--save", metavar="JSON", help="also write the rows to this file")
    p.add_argument("--plot", metavar="PNG", help="draw env-steps/s against workers, with the ideal line, to this file")
    args = p.parse_args(argv)
    rows = run(args)
    if args.json:
        print(json.dumps(rows))
    if args.save:
        Path(args.save).write_text(json.dumps(rows, indent=1) + "\n")
    if args.plot:
        plot_scale_out(rows, args.plot)
    return 0


def plot_scale_out(rows: list[dict], out: str | Path) -> Path:
    """Env-steps/s the learner consumed against the number of workers, one line per policy lag,
    each beside its ideal (W x its 1-worker rate), and the learner's own limit where measured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.2), dpi=110)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    cluster = [r for r in rows if r["mode"] == "cluster"]
    for i, lag in enumerate(sorted({r["max_policy_lag"] for r in cluster})):
        rs = sorted((r for r in cluster if r["max_policy_lag"] == lag), key=lambda r: r["workers"])
        w = [r["workers"] for r in rs]
        name = "synchronous" if lag == 0 else f"max_policy_lag {lag}"
        ax.plot(w, [r["env_steps_per_s"] for r in rs], marker="o", color=colors[i], label=f"{name}: measured")
        if all(r.get("ideal_env_steps_per_s") for r in rs):
            ax.plot(w, [r["ideal_env_steps_per_s"] for r in rs], ls="--", color=colors[i], alpha=0.6,
                    label=f"{name}: ideal (W x 1 worker)")
        # the learner's limit from the largest batch: small updates are dominated by fixed costs
        limit = rs[-1].get("update_samples_per_s")
        if limit and lag > 0:
            ax.axhline(limit, color=colors[i], ls=":", alpha=0.6,
                       label=f"{name}: learner's update limit ({rs[-1]['workers']} workers' batch)")
    for r in rows:
        if r["mode"] == "in-process":
            ax.axhline(r["env_steps_per_s"], color="grey", ls="-.", alpha=0.6, label="in-process trainer")
            break
    cap = next((r.get("worker_cpu") for r in cluster if r.get("worker_cpu")), None)
    pace = next((r.get("worker_pace_s") for r in cluster if r.get("worker_pace_s")), None)
    envs = next((r.get("envs_per_worker") for r in cluster), None)
    ax.set_xlabel("workers" + (f" (each capped at {cap:g} of a core, {envs} slots)" if cap else "")
                  + (f" (each paced to {pace:g} s per rollout, {envs} slots)" if pace else ""))
    ax.set_ylabel("env-steps/s consumed by the learner")
    ax.set_xscale("log", base=2)
    ax.set_xticks(sorted({r["workers"] for r in cluster}))
    ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return Path(out)


if __name__ == "__main__":
    sys.exit(main())
