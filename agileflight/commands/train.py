"""`agileflight train CONFIG [key=value ...] [--resume]`."""
from __future__ import annotations


def _train(args) -> int:
    import sys

    from agileflight.commands import end_of_run
    from agileflight.rl.networks import bf16_warning
    from agileflight.training.config import load_train_config
    from agileflight.training.trainer import Trainer

    overrides = list(args.overrides)
    if args.run:
        overrides.append(f"run={args.run}")
    if args.init_from:
        overrides.append(f"init_from={args.init_from}")
    cfg = load_train_config(args.config, overrides)
    trainer = Trainer(cfg, runs_dir=args.runs_dir, resume=args.resume)
    if cfg.ppo.network.bf16 and (warning := bf16_warning(cfg.device, "ppo.network.bf16")):
        print(warning, file=sys.stderr, flush=True)
    print(f"training {cfg.run}: {cfg.num_envs} slots x {cfg.rollout_steps} steps per iteration, "
          f"{cfg.total_env_steps:,} env-steps; files in {trainer.dir}", flush=True)
    trainer.train()
    print(end_of_run(trainer))
    return 0


def register(sub) -> None:
    p = sub.add_parser("train", help="train a policy in one process (the paper's Algorithm 1)",
                       description="Train in one process. CONFIG is a YAML in configs/experiments/; "
                       "key=value pairs override it (e.g. num_envs=256 ppo.lr=1e-4).")
    p.add_argument("config", help="experiment YAML, e.g. configs/experiments/st_splits.yaml")
    p.add_argument("overrides", nargs="*", help="key=value overrides (dotted keys)")
    p.add_argument("--resume", action="store_true", help="continue runs/<run>/ from its latest checkpoint")
    p.add_argument("--run", help="run name (default: the config's `run`)")
    p.add_argument("--init-from", metavar="CKPT",
                   help="start from this checkpoint's networks and normalizer (fresh optimizer, new run): fine-tuning")
    p.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    p.set_defaults(func=_train)
