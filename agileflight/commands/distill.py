"""`agileflight distill --teacher CKPT --config YAML [key=value ...]`: a vision student by DAgger."""
from __future__ import annotations


def _distill(args) -> int:
    import sys

    from agileflight.commands import end_of_run
    from agileflight.rl.networks import bf16_warning
    from agileflight.training.config import load_distill_config
    from agileflight.training.distill import Distiller

    overrides = list(args.overrides)
    if args.run:
        overrides.append(f"run={args.run}")
    if args.teacher:
        overrides.append(f"teacher={args.teacher}")
    cfg = load_distill_config(args.config, overrides)
    distiller = Distiller(cfg, runs_dir=args.runs_dir, resume=args.resume)
    for on, setting in ((cfg.dagger.bf16, "dagger.bf16"), (cfg.ppo.network.bf16, "ppo.network.bf16")):
        if on and (warning := bf16_warning(cfg.device, setting)):
            print(warning, file=sys.stderr, flush=True)
    print(f"distilling {cfg.teacher} into {cfg.run}: {cfg.num_envs} slots x {cfg.rollout_steps} steps per "
          f"iteration, {cfg.total_env_steps:,} env-steps; files in {distiller.dir}", flush=True)
    distiller.train()
    print(end_of_run(distiller))
    return 0


def register(sub) -> None:
    p = sub.add_parser("distill", help="teach a state policy's actions to a vision student (DAgger)",
                       description="Teacher-student distillation with DAgger: the student (CNN actor) flies "
                       "with a teacher-mixing schedule, the state teacher labels every visited state, the "
                       "student regresses on the aggregated dataset. Checkpoints read as training checkpoints.")
    p.add_argument("--teacher", help="the teacher's checkpoint (a state policy), e.g. models/generalist_state_spline/model.pt")
    p.add_argument("--config", required=True, help="distillation YAML, e.g. configs/experiments/generalist_vision_distill.yaml")
    p.add_argument("overrides", nargs="*", help="key=value overrides (dotted keys), e.g. num_envs=64 threads=1")
    p.add_argument("--run", help="run name (default: the config's `run`)")
    p.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    p.add_argument("--resume", action="store_true",
                   help="continue the run from its latest checkpoint (the dataset refills from the next iterations)")
    p.set_defaults(func=_distill)
