"""Env-steps a fine-tuned generalist needs to reach its specialist, against the specialist's own.

    python scripts/fine_tune_convergence.py [--tracks figure8 bigs kidney splits] [--json OUT]

Reads the training metrics of models/st_<track>/ and models/ft_<track>/ (or runs/ft_<track>/
while a fine-tune runs). Over training episodes, with a rolling median over 5 log records:
the specialist's final lap is the median best lap of its last 10 % of records; each run
"reaches" it at the first record with success >= 95 % and a lap within 2 % of that final lap.
Prints both env-step counts and the fine-tune's as a percentage of the specialist's (the
paper: 23.19 % on average), and each one's final training lap.
"""
from __future__ import annotations

import argparse
import json
import math
import statistics
from pathlib import Path

WINDOW, SUCCESS, LAP_TOL = 5, 0.95, 0.02


def records(path: Path) -> list[dict]:
    rows = [json.loads(s) for s in path.read_text().splitlines() if s.strip()]
    return [r for r in rows if r.get("episodes") and math.isfinite(r.get("lap_time_best") or math.nan)]


def rolling(rows: list[dict], key: str) -> list[float]:
    return [statistics.median(r[key] for r in rows[max(0, i - WINDOW + 1):i + 1]) for i in range(len(rows))]


def final_lap(rows: list[dict]) -> float:
    tail = rows[-max(1, len(rows) // 10):]
    return statistics.median(r["lap_time_best"] for r in tail)


def steps_to_reach(rows: list[dict], lap: float) -> int | None:
    laps, success = rolling(rows, "lap_time_best"), rolling(rows, "success_rate")
    for r, lp, sc in zip(rows, laps, success):
        if sc >= SUCCESS and lp <= lap * (1 + LAP_TOL):
            return int(r["env_steps"])
    return None


def metrics_of(name: str) -> Path:
    for p in (Path("models") / name / "metrics.jsonl", Path("runs") / name / "metrics.jsonl"):
        if p.is_file():
            return p
    raise FileNotFoundError(f"{name}: no metrics.jsonl in models/{name}/ or runs/{name}/")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tracks", nargs="+", default=["figure8", "bigs", "kidney", "splits"])
    ap.add_argument("--json", help="write the rows as JSON")
    args = ap.parse_args()
    out = []
    for track in args.tracks:
        st, ft = records(metrics_of(f"st_{track}")), records(metrics_of(f"ft_{track}"))
        target = final_lap(st)
        st_steps, ft_steps = steps_to_reach(st, target), steps_to_reach(ft, target)
        out.append({"track": track, "st_final_lap_s": target, "ft_final_lap_s": final_lap(ft),
                    "st_env_steps": st_steps, "ft_env_steps": ft_steps,
                    "ft_env_steps_total": int(ft[-1]["env_steps"]),
                    "ft_percent_of_st": 100.0 * ft_steps / st_steps if ft_steps and st_steps else None})
    print(f"{'track':<10}{'ST lap':>9}{'FT lap':>9}{'ST reaches':>13}{'FT reaches':>13}{'FT/ST':>8}  (training episodes)")
    for r in out:
        ft_s = f"{r['ft_env_steps'] / 1e6:.1f}M" if r["ft_env_steps"] else f">{r['ft_env_steps_total'] / 1e6:.1f}M"
        pct = f"{r['ft_percent_of_st']:.1f}%" if r["ft_percent_of_st"] is not None else "-"
        print(f"{r['track']:<10}{r['st_final_lap_s']:>8.3f}s{r['ft_final_lap_s']:>8.3f}s"
              f"{(r['st_env_steps'] or 0) / 1e6:>12.1f}M{ft_s:>13}{pct:>8}")
    done = [r["ft_percent_of_st"] for r in out if r["ft_percent_of_st"] is not None]
    if done:
        print(f"mean FT/ST over the {len(done)} tracks reached: {statistics.mean(done):.1f}% (the paper: 23.19%)")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
