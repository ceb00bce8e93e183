"""`agileflight experiment run NAME --seeds 0 1 2`: train one row of the results report per seed;
`agileflight experiment eval NAME --seeds 0 1 2`: evaluate each seed's checkpoints on both test sets."""
from __future__ import annotations

from pathlib import Path


def _config_path(name: str) -> Path:
    """The experiment's YAML: a path, or a name in configs/experiments/; a ConfigError if there is none."""
    from agileflight.config import ConfigError

    p = Path(name)
    if p.suffix not in (".yaml", ".yml"):
        p = Path("configs/experiments") / f"{name}.yaml"
    if not p.is_file():
        raise ConfigError(f"experiment {name!r}: no file {p} (see configs/experiments/)")
    return p


def _run(args) -> int:
    from agileflight.training.config import load_train_config
    from agileflight.training.trainer import Trainer

    path = _config_path(args.name)
    for k, seed in enumerate(args.seeds, 1):
        base = load_train_config(path, list(args.overrides))
        run = f"{base.run}_s{seed}"
        cfg = load_train_config(path, [*args.overrides, f"seed={seed}", f"run={run}", f"tasks.seed={seed}"]
                                if base.tasks.generator else [*args.overrides, f"seed={seed}", f"run={run}"])
        resume = args.resume and (Path(args.runs_dir) / run / "checkpoints" / "latest.pt").exists()
        print(f"experiment {base.run}, seed {seed} ({k} of {len(args.seeds)}): {cfg.total_env_steps:,} env-steps "
              f"in {args.runs_dir}/{run}"
              f"{' (resumed)' if resume else ''}", flush=True)
        trainer = Trainer(cfg, runs_dir=args.runs_dir, resume=resume, quiet=args.quiet)
        trainer.train()
    return 0


def _eval(args) -> int:
    from agileflight.cli import main
    from agileflight.training.config import load_train_config

    path = _config_path(args.name)
    base = load_train_config(path).run
    for seed in args.seeds:
        ckpts = Path(args.runs_dir) / f"{base}_s{seed}" / "checkpoints"
        if not (ckpts / "latest.pt").exists():
            raise FileNotFoundError(f"experiment {args.name!r}, seed {seed}: no checkpoint in {ckpts} "
                                    f"(agileflight experiment run {args.name} --seeds {seed})")
        # the checkpoint validation picked (the final one for runs without validation), and the final one
        picked = ckpts / ("best_val.pt" if (ckpts / "best_val.pt").exists() else "latest.pt")
        for ckpt, suffix in ((picked, ""), (ckpts / "latest.pt", "_final")):
            out = Path(args.out) / f"{base}_s{seed}{suffix}.json"
            print(f"experiment {base}, seed {seed}: {ckpt} -> {out}", flush=True)
            rc = main(["eval", "--checkpoint", str(ckpt), "--tracks", *args.tracks, "--runs", str(args.runs),
                       "--seed", str(args.seed), "--json", str(out), "-q"])
            if rc:
                return rc
    return 0


def register(sub) -> None:
    p = sub.add_parser("experiment", help="train an experiment (one results row) for several seeds",
                       description="Train configs/experiments/NAME.yaml once per seed, as runs/<run>_s<seed>/; "
                       "each seed also seeds the track generator's training stream.")
    esub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    r = esub.add_parser("run", help="train the seeds one after another")
    r.add_argument("name", help="an experiment in configs/experiments/ (e.g. generalist_state_spearman) or a YAML path")
    r.add_argument("overrides", nargs="*", help="key=value overrides for every seed (e.g. total_env_steps=5e7)")
    r.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds to train (default: 0)")
    r.add_argument("--resume", action="store_true", help="continue seeds whose run has a checkpoint")
    r.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    r.add_argument("-q", "--quiet", action="store_true", help="no per-iteration lines")
    r.set_defaults(func=_run)
    e = esub.add_parser("eval", help="evaluate each seed's picked and final checkpoints on the test sets",
                        description="For each seed, the checkpoint validation picked (best_val.pt, else the final "
                        "one) -> OUT/<run>_s<seed>.json and the final one -> OUT/<run>_s<seed>_final.json, "
                        "each written by agileflight eval.")
    e.add_argument("name", help="an experiment in configs/experiments/ or a YAML path")
    e.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds to evaluate (default: 0)")
    e.add_argument("--tracks", nargs="+", default=["configs/testset", "configs/testset_oof"],
                   help="track sets (default: both test sets)")
    e.add_argument("--runs", type=int, default=25, help="runs per track (default 25)")
    e.add_argument("--seed", type=int, default=0, help="seed of the start jitter (default 0)")
    e.add_argument("--out", default="docs/ablations", help="where the JSONs go (default: docs/ablations)")
    e.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    e.set_defaults(func=_eval)
