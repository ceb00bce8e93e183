"""In-process trainer speed: env-steps/s of `Trainer.train()` itself (task set, logging and checkpoints included).

Runs `agileflight train`'s loop on a throw-away run folder for a few iterations, one log
record per iteration, and reports the median env-steps/s over the iterations after the
first (which compiles and warms up), the overall rate over them, and where the time goes:
the loop's own split into collection and PPO update, and collection's split into simulation
and policy inference measured on a short separate sample.
"""
from __future__ import annotations

import json
import statistics
import tempfile
import time


def add_arguments(p) -> None:
    p.add_argument("--config", default="configs/experiments/generalist_state.yaml", help="experiment YAML")
    p.add_argument("--iterations", type=int, default=8, help="timed iterations (default 8, after 1 warm-up)")
    p.add_argument("overrides", nargs="*", help="key=value overrides, e.g. num_envs=512 threads=2")


def _inference_share(trainer, steps: int = 20) -> tuple[float, float]:
    """Seconds in simulation and in policy inference over `steps` control steps (after a warm-up)."""
    env, ppo = trainer.env, trainer.ppo
    obs = env.reset()
    for _ in range(5):  # the first steps compile the simulator
        obs, *_ = env.step(ppo.act(obs)[0])
    t_inf = t_sim = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        a, _ = ppo.act(obs)
        t1 = time.perf_counter()
        obs, *_ = env.step(a)
        t2 = time.perf_counter()
        t_inf += t1 - t0
        t_sim += t2 - t1
    return t_sim, t_inf


def run(args) -> list[dict]:
    import torch

    from agileflight.training.config import load_train_config
    from agileflight.training.trainer import Trainer

    base = load_train_config(args.config, list(args.overrides))
    batch = base.num_envs * base.rollout_steps
    overrides = list(args.overrides) + ["run=bench", "log_every_s=0", "tensorboard=false", "init_from=''",
                                        f"total_env_steps={batch * (args.iterations + 1)}"]
    cfg = load_train_config(args.config, overrides)
    if not args.json:
        print(f"timing agileflight train's loop on {args.config}: {args.iterations} iterations after 1 warm-up ...",
              flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, runs_dir=tmp, quiet=args.json)
        t_sim, t_inf = _inference_share(trainer)  # also compiles the simulator before the loop
        trainer.train()
        records = [json.loads(s) for s in (trainer.dir / "metrics.jsonl").read_text().splitlines()]
    logged = [r for r in records if "env_steps_per_s" in r]  # one per iteration (not validation)
    warmup, rows = logged[0], logged[1:]  # the first iteration compiles and warms up
    if not rows:
        raise RuntimeError("bench train: the loop logged no timed iteration (raise --iterations)")
    rates = [r["env_steps_per_s"] for r in rows]
    result = {
        "env_steps_per_s": statistics.median(rates),
        "env_steps_per_s_overall": (rows[-1]["env_steps"] - warmup["env_steps"]) / (rows[-1]["time"] - warmup["time"]),
        "env_steps_per_s_min": min(rates), "env_steps_per_s_max": max(rates),
        "collect_frac": statistics.median(r["collect_frac"] for r in rows),
        "sim_frac_of_collect": t_sim / (t_sim + t_inf),
        "inference_frac_of_collect": t_inf / (t_sim + t_inf),
        "config": args.config, "num_envs": cfg.num_envs, "rollout_steps": cfg.rollout_steps,
        "epochs": cfg.ppo.epochs, "minibatch": cfg.ppo.minibatch, "threads": torch.get_num_threads(),
        "iterations": len(rows), "checkpoint_every": cfg.checkpoint_every, "bf16": cfg.ppo.network.bf16,
        "compile": cfg.ppo.compile,
    }
    if not args.json:
        print(f"agileflight train's loop, {cfg.num_envs} drones x {cfg.rollout_steps} steps, {cfg.ppo.epochs} epochs, "
              f"{result['threads']} threads{', bfloat16 layers' if result['bf16'] else ''}"
              f"{', compiled update' if result['compile'] else ''} (median of {len(rows)} iterations)")
        print(f"  end to end      {result['env_steps_per_s']:>10,.0f} env-steps/s "
              f"(overall {result['env_steps_per_s_overall']:,.0f}; per iteration {result['env_steps_per_s_min']:,.0f}"
              f"..{result['env_steps_per_s_max']:,.0f})")
        print(f"  collection      {result['collect_frac']:.0%} of the time "
              f"(simulation {result['sim_frac_of_collect']:.0%}, inference {result['inference_frac_of_collect']:.0%})")
        print(f"  PPO update      {1 - result['collect_frac']:.0%} of the time")
    return [result]
