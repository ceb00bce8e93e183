"""Write docs/results.md from the committed evaluation JSONs under models/*/.

Each model folder holds eval_<set>.json files written by `agileflight eval --json`; this
script only formats them: run it after adding or re-running an evaluation.

    python scripts/results_table.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORE = ("splits", "figure8", "bigs", "kidney")
SETS = (("testset", "in-family test set"), ("testset_oof", "out-of-family test set"))


def kind(name: str) -> str:
    """Kind of an out-of-family test track: its family, or `published`."""
    return name.split("-")[1] if name.startswith("oof-") else "published"


# The paper's Table 1: generalist and single-track lap [s] on its four core tracks.
PAPER_TABLE1 = {"figure8": (2.940, 2.546), "bigs": (4.514, 4.099), "kidney": (3.202, 2.340), "splits": (5.140, 4.700)}


def lap_gap(results: dict[str, dict[str, dict]], generalist: str = "generalist_state") -> list[str]:
    """Per core track: the generalist's laps on the in-family test set against each specialist's on its own track."""
    g = {t["name"]: t for t in results.get(generalist, {}).get("testset", {}).get("tracks", [])}
    lines = ["| track | generalist fastest [s] | generalist mean [s] | specialist fastest [s] | specialist mean [s] | "
             "gap: 1 − specialist/generalist | paper: generalist / specialist [s] | paper gap |", "|---|---|---|---|---|---|---|---|"]
    gaps = []
    for track in CORE:
        st = results.get(f"st_{track}", {}).get(track)
        if st is None or track not in g:
            continue
        (s,) = st["tracks"]
        gt = g[track]
        pg, ps = PAPER_TABLE1[track]
        # the paper's measure (its 14.52 %): the share of the generalist's lap the specialist saves
        gap = (1 - s["fastest_lap_s"] / gt["fastest_lap_s"]) if gt["fastest_lap_s"] and s["fastest_lap_s"] else None
        if gap is not None:
            gaps.append(gap)
        lines.append(f"| {track} | {lap(gt['fastest_lap_s'])} | {lap(gt['mean_lap_s'])} | {lap(s['fastest_lap_s'])} | "
                     f"{lap(s['mean_lap_s'])} | {'-' if gap is None else f'{gap:.1%}'} | {pg:.3f} / {ps:.3f} | "
                     f"{1 - ps / pg:.1%} |")
    if gaps:
        paper = sum(1 - s_ / g_ for g_, s_ in PAPER_TABLE1.values()) / len(PAPER_TABLE1)
        lines.append(f"| mean of {len(gaps)} | | | | | {sum(gaps) / len(gaps):.1%} | | {paper:.2%} (4 tracks) |")
    return lines


def side_by_side(results: dict[str, dict[str, dict]]) -> list[str]:
    """One row per model: S_pw and success on both test sets."""
    lines = ["| model | in-family S_pw | in-family success | out-of-family S_pw | out-of-family success | env-steps |",
             "|---|---|---|---|---|---|"]
    for model, sets in results.items():
        if not any(k in sets for k, _ in SETS):
            continue
        cells = []
        for k, _ in SETS:
            r = sets.get(k)
            cells += [f"{r['s_pw']:.4f}", f"{r['success_rate']:.1%}"] if r else ["-", "-"]
        steps = next(r.get("env_steps", 0) for r in sets.values())
        lines.append(f"| {model} | " + " | ".join(cells) + f" | {steps:.3g} |")
    return lines


def oof_by_kind(results: dict[str, dict[str, dict]]) -> list[str]:
    kinds = ["published", "elements", "fourier", "lissajous", "polygon"]
    lines = ["| model | " + " | ".join(kinds) + " |", "|---|" + "---|" * len(kinds)]
    for model, sets in results.items():
        r = sets.get("testset_oof")
        if not r:
            continue
        cells = []
        for k in kinds:
            rows = [t for t in r["tracks"] if kind(t["name"]) == k]
            ok = sum(t["success_rate"] * t["runs"] for t in rows) / max(sum(t["runs"] for t in rows), 1)
            cells.append(f"{ok:.0%} ({len(rows)})")
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    return lines


def lap(x):
    return "-" if x is None else f"{x:.3f}"


def flight_stats() -> list[str]:
    """How each policy flies SplitS (docs/flight_stats/splits_<model>.json, scripts/flight_stats.py)."""
    lines = ["| policy | mean speed [m/s] | top speed [m/s] | mean thrust command (share of full) | "
             "steps at full thrust |", "|---|---|---|---|---|"]
    for model in ("generalist_state", "generalist_state_any_start", "ft_splits", "st_splits"):
        path = ROOT / "docs" / "flight_stats" / f"splits_{model}.json"
        if path.is_file():
            r = json.loads(path.read_text())
            lines.append(f"| {model} | {r['speed_mean']:.1f} | {r['speed_top']:.1f} | {r['thrust_mean']:.0%} | "
                         f"{r['thrust_at_max']:.1%} |")
    return lines


def start_pose_ablation() -> list[str]:
    """The generalist's second stage with and without random start poses, at the same budget
    (docs/ablation_start_poses/eval_*.json): S_pw and success on both test sets and by kind."""
    rows = [("random start poses (`generalist_state_any_start.yaml`)", "eval_any_start_50M.json"),
            ("starts lined up behind a gate (`generalist_state_gate_starts.yaml`)", "eval_gate_starts_50M.json")]
    kinds = ("published", "elements", "fourier", "lissajous", "polygon")
    lines = ["| second stage | in-family S_pw | in-family success | out-of-family S_pw | out-of-family success | "
             + " | ".join(kinds) + " |", "|---|---|---|---|---|---|" + "---|" * (len(kinds) - 1)]
    for label, name in rows:
        path = ROOT / "docs" / "ablation_start_poses" / name
        if not path.is_file():
            continue
        r = json.loads(path.read_text())
        sets = {Path(x["name"]).name: x for x in r["sets"]}
        by_kind: dict[str, list[float]] = {}
        for t in r["tracks"][sets["testset"]["num_tracks"]:]:
            by_kind.setdefault(kind(t["name"]), []).append(t["success_rate"])
        cells = [f"{sum(v) / len(v):.0%}" for v in (by_kind.get(k, []) for k in kinds) if v]
        lines.append(f"| {label} | {sets['testset']['s_pw']:.4f} | {sets['testset']['success_rate']:.1%} | "
                     f"{sets['testset_oof']['s_pw']:.4f} | {sets['testset_oof']['success_rate']:.1%} | " + " | ".join(cells) + " |")
    return lines


def fine_tuning(results: dict[str, dict[str, dict]]) -> list[str]:
    """Per core track: the generalist zero-shot, fine-tuned and the specialist (each on that
    track, 25 runs, seed 0), and the env-steps to reach the specialist (docs/fine_tune_convergence.json)."""
    conv_path = ROOT / "docs" / "fine_tune_convergence.json"
    conv = {r["track"]: r for r in json.loads(conv_path.read_text())} if conv_path.is_file() else {}
    g = {t["name"]: t for t in results.get("generalist_state", {}).get("testset", {}).get("tracks", [])}
    lines = ["| track | generalist zero-shot [s] | fine-tuned [s] | specialist [s] | fine-tune env-steps | "
             "env-steps to reach the specialist: fine-tune / specialist |", "|---|---|---|---|---|---|"]
    for track in CORE:
        ft = results.get(f"ft_{track}", {}).get(track)
        st = results.get(f"st_{track}", {}).get(track)
        if ft is None or st is None:
            continue
        (f,), (s,) = ft["tracks"], st["tracks"]
        c = conv.get(track)
        if c is None:
            reach = "-"
        elif c["ft_env_steps"] is None:
            reach = f"not within {c['ft_env_steps_total'] / 1e6:.1f}M / {c['st_env_steps'] / 1e6:.1f}M"
        else:
            reach = f"{c['ft_env_steps'] / 1e6:.1f}M / {c['st_env_steps'] / 1e6:.1f}M = {c['ft_percent_of_st']:.1f}%"
        zero = g.get(track, {}).get("fastest_lap_s")
        lines.append(f"| {track} | {lap(zero)} | {lap(f['fastest_lap_s'])} ({f['success_rate']:.0%}) | "
                     f"{lap(s['fastest_lap_s'])} ({s['success_rate']:.0%}) | {ft.get('env_steps', 0) / 1e6:.1f}M | {reach} |")
    return lines


def main() -> int:
    evals = sorted(ROOT.glob("models/*/eval_*.json"))
    if not evals:
        print("no models/*/eval_*.json found", file=sys.stderr)
        return 1
    lines = ["# Results", "",
             "Generated by `python scripts/results_table.py` from the evaluation JSONs in `models/`; "
             "each was written by the `agileflight eval` command recorded in that model's README.", "",
             "## Every evaluation", "",
             "| model | track set | tracks | runs/track | seed | S_pw | success | tracks flown | env-steps |",
             "|---|---|---|---|---|---|---|---|---|"]
    per_track = []
    results: dict[str, dict[str, dict]] = {}
    for p in evals:
        r = json.loads(p.read_text())
        model, tset = p.parent.name, p.stem.removeprefix("eval_")
        results.setdefault(model, {})[tset] = r
        lines.append(f"| {model} | {tset} | {len(r['tracks'])} | {r['runs']} | {r['seed']} | {r['s_pw']:.4f} | "
                     f"{r['success_rate']:.1%} | {r.get('tracks_flown', '-')} | {r.get('env_steps', 0):.3g} |")
        for t in r["tracks"]:
            if t["name"] in CORE:
                per_track.append((model, tset, t))
    lines += ["", "## Both test sets, side by side", "",
              "The in-family set (`configs/testset/`, `agileflight tracks testset --seed 0`) is the paper's protocol: "
              "9 human-designed tracks and 31 spline tracks of the paper's generator. The out-of-family set "
              "(`configs/testset_oof/`, `agileflight tracks testset --family oof --seed 0`) holds tracks that "
              "generator never makes: published layouts and tracks of the racing-element, Fourier, Lissajous and "
              "polygon families (docs/tracks.md). 25 runs per track, seed 0.", "",
              *side_by_side(results), "",
              "Out-of-family success by kind (tracks of that kind in brackets). The racing-element family is in "
              "the training mix of `configs/experiments/generalist_state.yaml`; the other kinds are never trained on.",
              "", *oof_by_kind(results)]
    lines += ["", "## Generalist against specialists (the paper's Table 1)", "",
              "The generalist (`models/generalist_state/`) on the core tracks of the in-family test set against a "
              "single-track policy trained on each (`models/st_<track>/`, evaluated on its own track); both 25 runs, "
              "seed 0. The paper's figures come from its own simulator, drone and layouts: only the gap compares.",
              "", *lap_gap(results)]
    lines += ["", "## Where training episodes start", "",
              "Both runs continue the 10^8-env-step snapshot of `configs/experiments/generalist_state.yaml` for "
              "5·10^7 env-steps with the same config and seed; they differ only in where training episodes start: a "
              "quarter of them from a random pose in front of a random gate (`env.random_start_pose: 0.25`, beside "
              "`random_start_gate: 0.25`), or half of them 2 m behind a random gate, facing it (`random_start_gate: 0.5`, "
              "the first stage's setting). The checkpoints are the runs' `step_0050M.pt`; 25 runs per track, seed 0.", "",
              *start_pose_ablation()]
    lines += ["", "## How the policies fly SplitS", "",
              "Where the generalist's time goes on the track where its gap is largest: 8 jittered runs of 600 control "
              "steps each, the first 100 (the start) left out (`python scripts/flight_stats.py models/<model>/model.pt "
              "splits --runs 8 --json docs/flight_stats/splits_<model>.json`). The specialist flies at full thrust most "
              "of the time; the generalist of the paper's configuration never does, holds its thrust command at about "
              "half of full and flies 30 % slower on average (the interim generalist crashes on SplitS and restarts, so "
              "its figures mix several starts); the fine-tune gets most of the way back.", "", *flight_stats()]
    lines += ["", "## Fine-tuning the generalist on one track", "",
              "The generalist (`models/generalist_state/`) trained on one core track with `--init-from` "
              "(`configs/experiments/ft_<track>.yaml`: the specialist's setup, learning rate 2·10^-4, 2·10^7 env-steps; "
              "the paper fine-tunes for 10^8). Fastest laps, 25 runs, seed 0 (success in brackets). The env-steps to reach "
              "the specialist are read from the training episodes of both runs "
              "(`python scripts/fine_tune_convergence.py --json docs/fine_tune_convergence.json`: success ≥ 95 % and a "
              "lap within 2 % of the specialist's final training lap; the paper: 23.19 % on average).", "",
              *fine_tuning(results)]
    lines += ["", "## Core tracks", "", "Core tracks (fastest lap over successful runs; mean ± std of each run's fastest lap):", "",
              "| model | track set | track | success | fastest lap [s] | mean lap [s] | ± std |", "|---|---|---|---|---|---|---|"]
    for model, tset, t in per_track:
        lines.append(f"| {model} | {tset} | {t['name']} | {t['success_rate']:.0%} | {lap(t['fastest_lap_s'])} | "
                     f"{lap(t['mean_lap_s'])} | {lap(t['std_lap_s'])} |")
    out = ROOT / "docs" / "results.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
