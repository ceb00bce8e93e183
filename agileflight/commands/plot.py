"""`agileflight plot RUN`: a run's training curves (metrics.jsonl) as a PNG."""
from __future__ import annotations


def _plot(args) -> int:
    from agileflight.viz.curves import metrics_path, plot_training, read_metrics

    path = metrics_path(args.run, args.runs_dir)
    out = args.out or path.with_name("training.png")
    plot_training(read_metrics(path), out, title=str(path))
    print(f"wrote {out}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("plot", help="plot a run's training curves (metrics.jsonl) to a PNG",
                       description="Episode return, gates per episode, success rate, best lap, action std and "
                       "task switches over env-steps; validation S_pw and success (in-family, "
                       "out-of-family) where the run validated; a --init-from run over its source's env-steps too.")
    p.add_argument("run", metavar="RUN", help="a run name (runs/RUN/metrics.jsonl), a run folder or a metrics.jsonl")
    p.add_argument("--out", help="the PNG to write (default: training.png beside the metrics file)")
    p.add_argument("--runs-dir", default="runs", help="where run names are looked up (default runs)")
    p.set_defaults(func=_plot)
