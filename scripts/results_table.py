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


KINDS = ("published", "elements", "fourier", "lissajous", "polygon")  # of the out-of-family test set


def kind_success(tracks: list[dict]) -> dict[str, float]:
    """{kind: mean success rate over its tracks} of out-of-family evaluation tracks."""
    by_kind: dict[str, list[float]] = {}
    for t in tracks:
        by_kind.setdefault(kind(t["name"]), []).append(t["success_rate"])
    return {k: sum(v) / len(v) for k, v in by_kind.items()}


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
    lines = ["| model | " + " | ".join(KINDS) + " |", "|---|" + "---|" * len(KINDS)]
    for model, sets in results.items():
        r = sets.get("testset_oof")
        if not r:
            continue
        cells = []
        for k in KINDS:
            rows = [t for t in r["tracks"] if kind(t["name"]) == k]
            ok = sum(t["success_rate"] * t["runs"] for t in rows) / max(sum(t["runs"] for t in rows), 1)
            cells.append(f"{ok:.0%} ({len(rows)})")
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    return lines


def lap(x):
    return "-" if x is None else f"{x:.3f}"


def core_laps(tracks: list[dict]) -> list[str]:
    """The fastest lap on each core track of an evaluation's `tracks`, 'crashes' where none was flown."""
    core = {t["name"]: t for t in tracks if t["name"] in CORE}
    return [lap(core[c]["fastest_lap_s"]) if c in core and core[c]["success_rate"] > 0 else "crashes" for c in CORE]


def flight_stats() -> list[str]:
    """How each policy flies SplitS (docs/flight_stats/splits_<model>.json, scripts/flight_stats.py)."""
    lines = ["| policy | mean speed [m/s] | top speed [m/s] | mean thrust command (share of full) | "
             "steps at full thrust |", "|---|---|---|---|---|"]
    for model in ("generalist_state_spline", "generalist_state_any_start", "ft_splits", "st_splits"):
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
    lines = ["| second stage | in-family S_pw | in-family success | out-of-family S_pw | out-of-family success | "
             + " | ".join(KINDS) + " |", "|---|---|---|---|---|---|" + "---|" * (len(KINDS) - 1)]
    for label, name in rows:
        path = ROOT / "docs" / "ablation_start_poses" / name
        if not path.is_file():
            continue
        r = json.loads(path.read_text())
        sets = {Path(x["name"]).name: x for x in r["sets"]}
        by_kind = kind_success(r["tracks"][sets["testset"]["num_tracks"]:])
        cells = [f"{by_kind[k]:.0%}" for k in KINDS if k in by_kind]
        lines.append(f"| {label} | {sets['testset']['s_pw']:.4f} | {sets['testset']['success_rate']:.1%} | "
                     f"{sets['testset_oof']['s_pw']:.4f} | {sets['testset_oof']['success_rate']:.1%} | " + " | ".join(cells) + " |")
    return lines


STAGE2 = ("stage 2: `generalist_state_any_start.yaml`, validation pick (`models/generalist_state_any_start/`)",
          ROOT / "models" / "generalist_state_any_start", "eval_testset")


def _both_sets(folder: Path, stem: str) -> tuple[dict, dict] | None:
    """The in-family and out-of-family results of one checkpoint: folder/stem.json and
    folder/stem_oof.json, or one JSON of both sets (`agileflight eval --tracks A B`, with its
    "sets"); None while they are missing."""
    one = folder / f"{stem}.json"
    if not one.is_file():
        return None
    a = json.loads(one.read_text())
    if "sets" in a:
        n = a["sets"][0]["num_tracks"]
        return ({**a, **a["sets"][0], "tracks": a["tracks"][:n]}, {**a, **a["sets"][1], "tracks": a["tracks"][n:]})
    two = folder / f"{stem}_oof.json"
    return (a, json.loads(two.read_text())) if two.is_file() else None


def stage_table(rows) -> list[str]:
    """Checkpoints of later training stages against each other on both test sets, by kind, and
    the core tracks' fastest laps. rows: (label, folder, stem), read by _both_sets; rows
    without results are left out."""
    lines = ["| checkpoint | stage env-steps | in-family S_pw | in-family success | out-of-family S_pw | "
             "out-of-family success | " + " | ".join(KINDS) + " | " + " | ".join(CORE) + " |",
             "|---" * (6 + len(KINDS) + len(CORE)) + "|"]
    for label, folder, stem in rows:
        pair = _both_sets(folder, stem)
        if pair is None:
            continue
        a, b = pair
        by_kind = kind_success(b["tracks"])
        cells = [f"{by_kind[k]:.0%}" if k in by_kind else "-" for k in KINDS]
        laps = core_laps(a["tracks"])
        lines.append(f"| {label} | {a['env_steps']:.3g} | {a['s_pw']:.4f} | {a['success_rate']:.1%} | {b['s_pw']:.4f} | "
                     f"{b['success_rate']:.1%} | " + " | ".join(cells) + " | " + " | ".join(laps) + " |")
    return lines if len(lines) > 3 else []


def later_stage(folder: str, label: str, config: str, final: str, title: str, intro: str, text: str,
                compare=(STAGE2,)) -> list[str]:
    """The section of a later stage: its validation pick and final checkpoint
    (docs/<folder>/eval_best_val_testset*.json, eval_final_testset*.json) after the rows of
    `compare` (the second stage's pick unless told), between the stage's description and what
    it showed; empty while the stage's JSONs are missing."""
    d = ROOT / "docs" / folder
    own = [(f"{label}: `{config}`, validation pick", d, "eval_best_val_testset"),
           (f"{label}: `{config}`, final ({final})", d, "eval_final_testset")]
    if not stage_table(own):
        return []
    return ["", f"## {title}", "", f"{intro} 25 runs per track, seed 0; fastest laps on the in-family set's core "
            "tracks [s].", "", *stage_table([*compare, *own]), "", text]


MIN_STD_TEXT = ("The floor made the validation score rise (0.203 at best in stage 2, its pick; 0.220 in stage 3, at "
                "5.63·10^7 env-steps; it fell again after 6·10^7), but the test sets did not follow: in-family a "
                "little better and faster on Figure8, BigS and Kidney, out-of-family no better. The validation "
                "set (16 tracks, 4 runs each) picks too coarsely to tell such checkpoints apart, and the floor is "
                "not what the out-of-family tracks need. The committed generalist stays the second stage's pick.")


WIDENED_TEXT = ("Its validation pick (at 2.05·10^7 env-steps) flies more out-of-family runs than stage 2's (52.8 % "
                "against 49.0 %, S_pw 0.1397 against 0.1288) at the same in-family success (77.4 % against 77.5 %), "
                "and flies SplitS again in a quarter of the runs. The gain is in the Fourier tracks (99 % against 62 %); "
                "the Lissajous tracks fell to 2.5 % (from 20 %), the published layouts stay at about 0 and the racing "
                "elements at 43 %. Flown on the Lissajous tracks, the policy crashes into a gate that sits at the apex "
                "of a lobe, where the path turns by 150° or more within 2 m of the gate: hairpins between two gates "
                "side by side are not that element. The final checkpoint trades in-family success (67.1 %) for "
                "out-of-family (55.2 %). Neither replaces a committed model.")


LOOPS_TEXT = ("The validation pick (at 2.05·10^7 env-steps) is about level with stage 2's: worse in-family (73.9 % "
              "against 77.5 %), a little better out-of-family (50.3 % against 49.0 %). The final checkpoint is better on "
              "both: in-family success 86.3 % (S_pw 0.2205) against 77.5 % (0.2011), out-of-family 52.1 % (0.1367) "
              "against 49.0 % (0.1288), and it flies SplitS again; it was not picked, so it is reported, not adopted. On "
              "the validation set the run stayed below stage 2's pick throughout (best score 0.201 against 0.2096; "
              "out-of-family validation success 31-38 % against 47 %; stage 2's pick flown by the trainer's validator on "
              "the same 32 tracks, seed 0, 4 runs): with two Lissajous figures among 16 out-of-family tracks and 4 runs "
              "each, the set does not rank these checkpoints as the test sets do. By kind, the gain is in the Fourier "
              "tracks (90 % against 62 %); the Lissajous tracks fell from 20 % to 10 %: loops between gates do not teach "
              "the lobes of a figure, and the racing elements stay at 42-44 %.")


UNIFORM_MIX_TEXT = ("Far more turn-back pairs in training did not teach the turn round: the validation pick (at 1.54·10^7 "
                    "env-steps, the run's best validation score 0.194) is level with the loops stage's (in-family 73.9 % "
                    "both, out-of-family 51.5 % against 50.3 %, S_pw 0.1372 against 0.1329), the Lissajous tracks stay at "
                    "16 % (loops 8 %, stage 2 20 %) and the racing elements at 41 %; the final checkpoint is worse on both "
                    "sets. What the policy lacks on the lobes of a figure is not experience of gates that lie behind the "
                    "last one. Neither checkpoint replaces a committed model.")


def distance_cap() -> list[str]:
    """Committed models flown with and without env.gate_distance_cap (docs/gate_distance_cap/)."""
    d = ROOT / "docs" / "gate_distance_cap"
    rows = []
    for model in ("generalist_state_spline", "generalist_state_any_start"):
        rows += [(f"`models/{model}/`", ROOT / "models" / model, "eval_testset"),
                 (f"`models/{model}/`, `--gate-distance-cap 10`", d, model)]
    table = stage_table(rows)
    return ["", "## Far gates observed at a capped distance", "", CAP_INTRO, "", *table, "", CAP_TEXT] if table else []


CAP_INTRO = ("`env.gate_distance_cap` observes a gate farther than the cap at the cap, in its direction, its shape "
             "kept (docs/design.md). The two committed generalists, trained without it, flown with it "
             "(`agileflight eval --checkpoint models/<model>/model.pt --tracks configs/testset configs/testset_oof "
             "--runs 25 --seed 0 --gate-distance-cap 10 --json docs/gate_distance_cap/<model>.json`). The cap was set "
             "from the training distribution before any test run: over 300 tracks of the loops stage's mix, 99 % of "
             "the distances from a gate (or the start) to the next are below 10.5 m, the largest 13.2 m; the "
             "published layouts reach 14.2 m (CPC, SplitS), AlphaPilot 38.5 m. No other value was flown on the test "
             "sets (a first look at AlphaPilot alone, 8 runs at 8, 10 and 12 m, flew no run at any of them). 25 runs "
             "per track, seed 0; fastest laps on the in-family set's core tracks [s].")


CAP_TEXT = ("In-family nothing moves (82.6 % and 77.8 % against 82.6 % and 77.5 %). Out of family the cap helps "
            "where the policy met a gate pair farther apart than it trained on: the paper-configuration generalist "
            "flies CPC in every run (none without), the interim one both SplitS variants in 12 % and 32 % of the runs "
            "(none without). The first also loses runs: polygon-04 72 % to 36 %, where a side of more than 10 m now "
            "looks shorter than it is, and the envsim SplitS 16 % to 4 %. Net +1.7 and +2.3 points out of family. A policy trained with the cap "
            "would learn the capped values as they are; none has been yet.")


CAP_TRAINED_TEXT = ("Trained with the cap, both checkpoints fly more of the out-of-family set than the uncapped run's at the "
                    "same budget and seed: 57.6 % at the validation pick (53.6 % uncapped) and 61.0 % at 5·10^7 (50.1 %), "
                    "S_pw 0.1512 and 0.1554 against 0.1426 and 0.1376, with the in-family set level (88.5 % against 89.8 %) "
                    "or better (92.7 % against 88.8 %), though 0.3-0.7 s slower on BigS. The gain is in the racing elements "
                    "and the Lissajous figures; the published layouts stay where they were (0-8 %): CPC and AlphaPilot, "
                    "whose gates lie farthest apart, are flown by neither run. Seed 1 of the uncapped run reached 56.2 % and "
                    "58.6 %: one seed of the capped run is at the edge of that spread, not beyond it.")

DIVES_TEXT = ("The dives are what the published layouts lacked. Out of family, their four (AlphaPilot, CPC and "
              "agile_flight's two envsim SplitS files) go from 0 % at the uncapped run's validation pick and 7 % at its "
              "5·10^7 snapshot to 52 % and 18 % (CPC 100 % and 0 %, the envsim SplitS 24 % and 40 %, the older envsim "
              "file 84 % and 32 %, AlphaPilot 0 %); in family, SplitS itself from 0 % and 68 % to 16 % and 100 %. Out of "
              "family as a whole 56.4 % and 56.8 % against 53.6 % and 50.1 %, in family 89.6 % and 92.5 % against 89.8 % "
              "and 88.8 %, BigS 0.1-0.2 s faster; the racing elements fell (42 % against 48-53 %). Which SplitS-like "
              "layouts a checkpoint flies still changes from one checkpoint to the next: one seed, two checkpoints.")


CLEARANCE_TEXT = ("Out of family 57.4 % and 58.0 % (S_pw 0.1541 and 0.1557) against 53.6 % and 50.1 % (0.1426 and 0.1376), "
                  "in family 89.5 % and 86.6 % against 89.8 % and 88.8 %, a little slower on BigS and Kidney; SplitS and "
                  "the published layouts are not flown. The margin did not remove the crashes it was aimed at: flown "
                  "on the same development set (`python scripts/crash_sites.py "
                  "runs/generalist_state_body_broad_clearance/checkpoints/latest.pt DEV/oof-*.yaml --json "
                  "docs/crash_sites/generalist_state_body_broad_clearance_dev7.json`), the final checkpoint crashes "
                  "on 14 of 36 tracks as before, 12 of them into the frame of the gate it flies at, now 0.6-1.4 m off "
                  "its centre: the policy misses those gates by more than a margin, late in the turn onto them.")


BROAD_INTRO = ("Every stage above continues a policy first trained on a narrower mix. These runs train from scratch "
               "on the loops stage's mix (the paper's spline generator 0.3, wider splines 0.2, racing elements 0.15, "
               "wider elements 0.1, loops 0.25) with its start poses (a quarter of the episodes from a random pose in "
               "front of a random gate, a quarter 2 m behind one) and its validation set (`validation.scale: 2`), in the "
               "body frame (`generalist_state_body_broad.yaml`, a 5·10^8 run shown at its 5·10^7 snapshot: with the "
               "adaptive learning rate that is what a 5·10^7 run ends with; seed 1 is a 5·10^7 run of the same config, "
               "`agileflight experiment run generalist_state_body_broad total_env_steps=5e7 threads=1 --seeds 1`) and in "
               "the world frame (`generalist_state_broad.yaml`, the one change). The body-frame row trained on the "
               "paper's tracks and continued on the same mix (`generalist_state_body_loops.yaml`) is shown as it stood "
               "when it was stopped, at 2.82·10^7 env-steps of that stage. 25 runs per track, seed 0; fastest laps on "
               "the in-family set's core tracks [s].")


BROAD_TEXT = ("Trained from scratch on the broad mix, both frames fly more of the out-of-family set than any stage "
              "continued from a narrower policy (validation picks: 53.6 % and 56.2 % in the body frame, seeds 0 and 1, "
              "59.8 % in the world frame, against 49.0-52.8 % for stage 2 and the stages after it), and the Lissajous "
              "figures, which no stage flew in more than a quarter of the runs, reach 39-50 %. The body frame is what "
              "makes it fast: in-family S_pw 0.2577 and 0.2511 at 89.8 % and 87.5 % success against 0.1680 at 77.0 % "
              "in the world frame, out-of-family S_pw 0.1426 and 0.1485 against 0.1304, and laps on Figure8, BigS and "
              "Kidney 0.18-0.48 s faster than stage 2's. Both seeds' picks clear the in-family bar of the committed "
              "generalist (0.2240 / 82.6 %) with 2.6-2.7 times its out-of-family S_pw (0.0551). A policy that learned "
              "the paper's tracks first did not learn the mix: continued on it, the body-frame row's training episodes "
              "stayed at 2 % success for 2.8·10^7 env-steps (35-44 % for the same config from scratch by then) and its "
              "validation out-of-family success at 6-16 %. Between the frames, out-of-family success differs by less "
              "than two checkpoints of one run do (the world-frame run: 59.8 % at its pick, 50.4 % at its end); one "
              "world-frame seed so far.")


# generalist_state_body_broad seed 0 at 5e7 env-steps: what the one-change runs below compare with
BODY_BROAD_5E7 = (
    ("body frame, broad mix: `generalist_state_body_broad.yaml` seed 0, validation pick within 5·10^7",
     ROOT / "docs" / "ablation_body_broad", "eval_best_val_0050M"),
    ("body frame, broad mix: `generalist_state_body_broad.yaml` seed 0, at 5·10^7",
     ROOT / "docs" / "ablation_body_broad", "eval_step_0050M"))


# generalist_state_body_broad_plus seed 0 at 5e7 env-steps (a snapshot of its 5e8 run): what its one-change runs compare with
PLUS_5E7 = (
    ("the three together: `generalist_state_body_broad_plus.yaml` seed 0, validation pick within 5·10^7",
     ROOT / "docs" / "ablation_body_broad_plus", "eval_best_val_testset"),
    ("the three together: `generalist_state_body_broad_plus.yaml` seed 0, at 5·10^7",
     ROOT / "docs" / "ablation_body_broad_plus", "eval_final_testset"))

DEV_SET = ("The development set is `agileflight tracks testset --family oof --seed 7 --out runs/dev7`, its 36 "
           "generated tracks (`runs/dev7/oof-*.yaml`: 12 racing elements, 8 each of Fourier, Lissajous and polygon; "
           "the four published layouts are the test set's own and are left out): the out-of-family generators at "
           "another seed, for choosing between checkpoints without looking at a test set. 25 runs per track, seed 0.")


PLUS_INTRO = ("`generalist_state_body_broad_plus.yaml` trains the broad mix in the body frame with the three changes "
              "above that each lifted out-of-family success at 5·10^7 env-steps, together: the gate distance capped at "
              "10 m, split-S dives at every height and 0.1 m of frame clearance in training, for the paper's 5·10^8 "
              "env-steps. Its 5·10^7 snapshot (`step_0050M.pt`) and its validation pick as it stood then, against "
              "`generalist_state_body_broad.yaml` at the same seed and budget (the adaptive learning rate does not "
              "depend on the total).")

PLUS_TEXT = ("Together they are about as good as the best of them alone, not better: out of family 61.3 % and 61.1 % "
             "(S_pw 0.1499 and 0.1490) against 57.4-61.0 % for each change alone and 53.6 % and 50.1 % for the broad "
             "mix, in family 88.0 % and 93.4 %. The racing elements rise to 68-74 % (42-67 % alone), and the laps are "
             "slower: Figure8 4.56-4.62 s, Kidney 3.96-4.00 s against 4.38-4.50 s and 3.64-3.84 s. SplitS is not flown, "
             "though the dives alone flew it; of the published layouts a quarter of the runs at 5·10^7. The run goes "
             "on to 5·10^8.")

DEV_TEXT = ("On the development set the 5·10^7 snapshot of the three together is ahead of its validation pick "
            "(74.7 % against 67.9 %), which the out-of-family test set does not separate (61.1 % and 61.3 %), and "
            "both are ahead of the committed broad-mix model (62.1 %). Of its snapshots every 10^7 env-steps from "
            "4·10^7 to 10^8 the one at 7·10^7 flies the most (80.0 %; the others 69.1-74.7 %): it was the "
            "committed generalist until the run ended (`models/generalist_state/step_0070M.pt`), with 96.3 % and "
            "70.9 % success on the two test sets (S_pw 0.2599 and 0.1733). Averaging the weights of three snapshots 10^7 "
            "env-steps apart (`python scripts/average_checkpoints.py runs/generalist_state_body_broad_plus/checkpoints/"
            "step_00{40,50,60}M.pt --out runs/plus_at50/avg_40_60.pt`) flies fewer runs than any of the three "
            "(64.1 % against 69.1-74.7 %): which tracks a snapshot fails is not noise around a common solution that "
            "the mean recovers. The run went on: its snapshots from 1.1 to 1.6·10^8 fly 67.3-78.4 % (by kind, the "
            "racing elements 59-82 % and the Lissajous figures 40-68 % from one snapshot to the next), none of them "
            "more than the 7·10^7 one. From 1.8 to 2.2·10^8 they fly 78.0-81.4 %; the one at 1.9·10^8 (81.4 %, S_pw "
            "0.1908) is the first above the 7·10^7 one, and on the test sets (25 runs per track, seed 0, "
            "`docs/ablation_body_broad_plus/eval_step_0190M_testset*.json`) it flies 95.0 % in family (S_pw 0.2696, "
            "39 of 40 tracks) and 59.7 % out of family (S_pw 0.1590, 26 of 40) against the model's 96.3 % and "
            "70.9 %: as with replay below, a development gain of a point or two does not carry over, and the 7·10^7 "
            "snapshot stays the model. A second development set drawn the same way at seed 8 (`agileflight tracks "
            "testset --family oof --seed 8`, its 36 generated tracks, 25 runs, seed 0; "
            "`docs/ablation_body_broad_plus/eval_*_dev8.json`) ranks the two as seed 7 does: 51.9 % (S_pw 0.1240) "
            "for the model, 56.9 % (0.1419) for the 1.9·10^8 snapshot. One model flies 52 % of one such set, 80 % "
            "of another and 71 % of the test set (which alone holds the published layouts): a 40-track set's "
            "success moves by tens of points with the seed that draws it, far more than the checkpoints differ. "
            "From 2.3 to 2.6·10^8 the snapshots fly 78.2-80.6 %; from 2.7·10^8 on they lose ground step by step, "
            "to 68.8 % at 3.6·10^8, 67.1 % (S_pw 0.1648) at 3.671·10^8 (then committed as `resume.pt`) and "
            "66.3-70.8 % at 3.7-3.9·10^8, while the run's own small "
            "validation set rises (in family 0.94 -> 1.00, out of family 0.64-0.73; validation score 0.262 at "
            "3.64·10^8, its best) and the action std falls to 0.018: later training gains in family and loses the unseen "
            "families, though its laps there get faster (S_pw per success rises). Beside the specialists (Table 1's "
            "columns) the 3.671·10^8 checkpoint flies all four core tracks in every run, 11.7-18.7 % slower, a mean "
            "gap of 14.3 % (`docs/ablation_body_broad_plus/eval_resume_0367M_core.json`). From 4·10^8 on the "
            "decline turns: 72.7 % at 4·10^8, 75.1-76.6 % from 4.3 to 4.9·10^8 and 76.0 % (S_pw 0.1837) at the "
            "end, 5·10^8. On both development sets (seed 8 below) the final checkpoint flies as many runs as the "
            "7·10^7 snapshot (66.8 % against 65.9 % on average) at a higher S_pw on each (0.1837 against 0.1777, "
            "0.1457 against 0.1240): it is picked and is `models/generalist_state/` (picture: "
            "`models/generalist_state/selection.png`). On the test sets it flies as many out-of-family runs as the "
            "7·10^7 snapshot, more in family and faster on both:")


G3_INTRO = ("`generalist_state_body_broad_plus_g3.yaml` is the three together observing three gates ahead instead of "
            "the paper's two (`env.gates_observed: 3`: the third gate's corners from the second's, 52 values), so that "
            "a slalom's or hairpin's line can be set up one gate earlier; against the three together's 5·10^7 "
            "snapshot and validation pick, same seed, budget and validation set.")

G3_TEXT = ("On the test sets it is ahead out of family (64.7 % and 65.5 %, S_pw 0.1541 and 0.1633, against 61.3 % "
           "and 61.1 %), most of it on the four published layouts (55-60 % against 0-25 %), and it flies all four core "
           "tracks, SplitS included (7.84 s and 7.58 s), where the three together fly three; in family 89.7 % and "
           "89.8 %. On the development set, which leaves the published layouts out, it is behind (63.9 % and 62.3 % "
           "against 67.9 % and 74.7 %); both sets have it lower on the polygons (development 60-61 % against 88 %, "
           "test 62-64 % against 75-76 %), and the racing elements and Fourier tracks move in opposite directions on "
           "the two. One seed of each; the development set decides what is adopted, and it does not adopt the third "
           "gate.")


REPLAY_INTRO = ("`generalist_state_replay.yaml` continues the 5·10^8 run of the three together from its 1.792·10^8 "
                "env-steps (`resume.pt`'s networks and normalizer, a fresh optimizer and task set, learning rate "
                "2·10^-4) with failed-track replay (docs/switching.md): a track switched out while the policy still "
                "crashed on it (2 or more crashes per 1000 env-steps over its last 20 iterations) comes back as a "
                "later new task with probability 0.3, at most 3 times. Its snapshots every 10^7 env-steps were flown on "
                "the development set (25 runs per track, seed 0; those JSONs are not kept): 84.8 % success (S_pw "
                "0.1955) after 10^7 env-steps of replay, 78.2 % after 2·10^7, 81.9 % after 3·10^7, 85.1 % after "
                "4·10^7, 85.4 % (0.1987) after 5·10^7 and 84.3 % after 6·10^7, where the run without replay "
                "stayed at 67.3-78.4 % from 1.1 to 1.6·10^8 and its 7·10^7 snapshot flies "
                "80.0 %. The development pick, 5·10^7 env-steps of replay, on the test sets, 25 runs per track, "
                "seed 0, against the committed model of the three together:")

REPLAY_TEXT = ("The development set's gain did not carry over to the out-of-family test set: in-family the replay "
               "checkpoint is a little ahead (96.8 % against 96.3 %, all 40 tracks flown), out-of-family it is behind "
               "(62.3 % against 70.9 %, S_pw 0.1618 against 0.1733, 27 of 40 tracks flown): it lost the published "
               "layouts (0 % against 20 %) and racing elements (67 % against 76 %). Per track success is all or nothing, so 7 "
               "development tracks rank such checkpoints by a handful of tracks. Replay stays available "
               "(`tasks.replay`, off by default); it replaces no committed model.")

DEV_MODELS = {70: " (`models/generalist_state/step_0070M.pt`)", 500: " (the final, `models/generalist_state/`)"}


def snapshot_label(millions: int) -> str:
    """A snapshot of the 5·10^8 run in the development tables, the committed ones named."""
    return f"the three together, at {steps_label(millions)}" + DEV_MODELS.get(millions, "")

FINAL_ROWS = (
    ("the three together at 7·10^7 (`models/generalist_state/step_0070M.pt`, the development pick until 5·10^8)",
     ROOT / "docs" / "ablation_body_broad_plus", "eval_step_0070M_testset"),
    ("the run's validation pick (`best_val.pt`, 3.64·10^8)", ROOT / "docs" / "ablation_body_broad_plus",
     "eval_best_val_0364M_testset"),
    ("the final checkpoint, 5·10^8 (`models/generalist_state/`, the development pick)", ROOT / "models" / "generalist_state",
     "eval_testset"))

FINAL_TEXT = ("At 5·10^8 env-steps the generalist flies 97.2 % of the in-family runs (S_pw 0.2790, 39 of 40 tracks) "
              "and 70.4 % of the out-of-family ones (S_pw 0.1853, 32 of 40), the 7·10^7 snapshot 96.3 % and 70.9 % "
              "(S_pw 0.2599 and 0.1733): the out-of-family target of 80 % is not met. By kind it gains the published "
              "layouts (43 % against 20 %), Lissajous figures and polygons, and loses racing elements (61 % against "
              "76 %) and Fourier tracks; its core-track laps are 4.4-7.5 % faster (Table 1). The run's own validation pick (3.64·10^8, near where the development set was "
              "lowest) flies fewer of both, 94.4 % and 65.0 %. Both development sets, 25 runs per track, seed 0:")

REPLAY_ROWS = (
    ("the three together at 7·10^7 (`models/generalist_state/step_0070M.pt`)",
     ROOT / "docs" / "ablation_body_broad_plus", "eval_step_0070M_testset"),
    ("with replay: `generalist_state_replay.yaml`, 5·10^7 env-steps after 1.792·10^8 (development pick)",
     ROOT / "docs" / "ablation_replay", "eval_step_0050M_testset"))


def steps_label(millions: int) -> str:
    """Env-steps given in millions as the tables write them: 4·10^7, 10^8, 1.2·10^8."""
    exp = len(str(millions)) + 5
    lead = millions / 10 ** (exp - 6)
    return f"10^{exp}" if lead == 1 else f"{lead:g}·10^{exp}"


def snapshots(folder: Path, tag: str) -> list[tuple[int, Path]]:
    """(millions of env-steps, path) of every eval_step_<NNNN>M_<tag>.json in folder, in order."""
    found = [(int(p.name.split("_")[2][:-1]), p) for p in folder.glob(f"eval_step_*M_{tag}.json")]
    return sorted(found)


def dev_table(rows) -> list[str]:
    """Checkpoints on the development set: S_pw, success and success by kind. rows: (label, JSON path);
    rows whose JSON is missing are left out."""
    kinds = [k for k in KINDS if k != "published"]
    lines = ["| checkpoint | S_pw | success | " + " | ".join(kinds) + " |", "|---" * (3 + len(kinds)) + "|"]
    for label, path in rows:
        if not path.is_file():
            continue
        r = json.loads(path.read_text())
        by_kind = kind_success(r["tracks"])
        lines.append(f"| {label} | {r['s_pw']:.4f} | {r['success_rate']:.1%} | "
                     + " | ".join(f"{by_kind[k]:.0%}" if k in by_kind else "-" for k in kinds) + " |")
    return lines if len(lines) > 2 else []


def plus_runs() -> list[str]:
    """generalist_state_body_broad_plus's 5e7 snapshot against the broad mix, and the runs that
    change one thing against it, on both test sets and on the development set."""
    plus, g3 = ROOT / "docs" / "ablation_body_broad_plus", ROOT / "docs" / "ablation_body_broad_plus_g3"
    lines = later_stage(plus.name, "the three together", "generalist_state_body_broad_plus.yaml",
                        "the 5·10^7 snapshot of its 5·10^8 run", "The three together", PLUS_INTRO, PLUS_TEXT,
                        compare=BODY_BROAD_5E7)
    lines += later_stage(g3.name, "three gates", "generalist_state_body_broad_plus_g3.yaml",
                         "5·10^7 env-steps", "Three gates observed", G3_INTRO, G3_TEXT, compare=PLUS_5E7)
    dev = dev_table([
        ("`models/generalist_state_body_broad/` (8.7·10^7)", plus / "eval_body_broad_model_dev7.json"),
        ("the three together, validation pick within 5·10^7", plus / "eval_best_val_dev7.json"),
        ("the three together, at 5·10^7", plus / "eval_final_dev7.json"),
        *[(snapshot_label(m), path) for m, path in snapshots(plus, "dev7") if m != 50],  # 5e7's is eval_final_dev7.json
        ("the three together, the mean of its 4, 5 and 6·10^7 weights", plus / "eval_avg_40_60_dev7.json"),
        ("three gates, validation pick", g3 / "eval_best_val_dev7.json"),
        ("three gates, final (5·10^7)", g3 / "eval_final_dev7.json")])
    if dev:
        lines += ["", "On the development set:", "", DEV_SET, "", *dev, "", DEV_TEXT, "", *stage_table(FINAL_ROWS),
                  "", FINAL_TEXT, "", *two_dev_table([(snapshot_label(m), path, plus / f"eval_step_{m:04d}M_dev8.json")
                                                     for m, path in snapshots(plus, "dev7")])]
    replay = stage_table(REPLAY_ROWS)
    if replay:
        lines += ["", "### Failed-track replay", "", REPLAY_INTRO, "", *replay, "", REPLAY_TEXT]
    return (lines + domain_randomization() + wider_networks() + opening_reward() + replay_from_the_end()
            + crash_penalty() + far_side() + turnaround_ft() + from_scratch())


DR_INTRO = ("`generalist_state_dr.yaml` continues the 7·10^7 snapshot (`models/generalist_state/step_0070M.pt`) for 5·10^7 "
            "env-steps with each slot's drone drawn once within ±10 % of mass, inertia and thrust and ±20 % of drag "
            "(`env.sim.randomization`; evaluation flies the nominal drone), learning rate 3·10^-4 (the run's own at "
            "7·10^7), everything else the run's: a policy that cannot know its exact thrust-to-weight ratio might "
            "keep more margin in the turn onto a gate. Its snapshots on both development sets (seeds 7 and 8, 36 "
            "generated out-of-family tracks each, 25 runs per track, seed 0; `docs/ablation_dr/`):")

DR_TEXT = ("Randomized dynamics neither lift nor lower the development sets: the mean of the two stays at 64.8-66.4 % "
           "against the starting model's 65.9 %, while the run without randomization fell to 72.4-73.9 % on seed 7 "
           "from 8·10^7 to 10^8. Which tracks fail moves from one snapshot to the next (on seed 8 three Fourier tracks "
           "go from 0 % to 96-100 % and back), the share does not. Its 5·10^7 snapshot flies Figure8 in 4.500 s, BigS "
           "in 5.720 s and Kidney in 3.860 s, faster than the starting model, and no longer SplitS "
           "(`docs/ablation_dr/eval_step_0050M_core.json`). Not adopted; no test-set evaluation.")


def two_dev_table(rows) -> list[str]:
    """Checkpoints on the development sets of seeds 7 and 8: success and S_pw on each, the mean success.
    rows: (label, dev7 JSON, dev8 JSON or None where seed 8 was never flown: dashes); rows with a JSON
    missing are left out."""
    lines = ["| checkpoint | seed 7 success | seed 7 S_pw | seed 8 success | seed 8 S_pw | mean success |",
             "|---|---|---|---|---|---|"]
    for label, a, b in rows:
        if not (a.is_file() and (b is None or b.is_file())):
            continue
        ra = json.loads(a.read_text())
        cells = f"| {label} | {ra['success_rate']:.1%} | {ra['s_pw']:.4f} | "
        if b is None:
            lines.append(cells + "- | - | - |")
            continue
        rb = json.loads(b.read_text())
        lines.append(cells + f"{rb['success_rate']:.1%} | {rb['s_pw']:.4f} | "
                     f"{(ra['success_rate'] + rb['success_rate']) / 2:.1%} |")
    return lines if len(lines) > 2 else []


def continuation(title: str, intro: str, text: str, start: tuple, folder: str, label: str) -> list[str]:
    """A run that continues a committed checkpoint, its snapshots on both development sets
    (docs/<folder>/eval_step_<N>M_dev{7,8}.json) below the start's row: (label, dev7 JSON, dev8 JSON)."""
    docs = ROOT / "docs" / folder
    table = two_dev_table([start, *[(f"{label}, {steps_label(m)} env-steps after it", path,
                                     docs / f"eval_step_{m:04d}M_dev8.json") for m, path in snapshots(docs, "dev7")]])
    return ["", f"### {title}", "", intro, "", *table, "", text] if table else []


PLUS = ROOT / "docs" / "ablation_body_broad_plus"
START_5E8 = ("`models/generalist_state/` (5·10^8, the start)", PLUS / "eval_step_0500M_dev7.json",
             PLUS / "eval_step_0500M_dev8.json")


def domain_randomization() -> list[str]:
    start = ("`models/generalist_state/step_0070M.pt` (7·10^7, the start)", PLUS / "eval_step_0070M_dev7.json",
             PLUS / "eval_step_0070M_dev8.json")
    return continuation("Randomized dynamics", DR_INTRO, DR_TEXT, start, "ablation_dr", "randomized")


WIDE_INTRO = ("`generalist_state_wide_ft.yaml` grows the committed 5·10^8 generalist (`models/generalist_state/`) to "
              "256 × 256 hidden units, actor and critic (`init_from_widen`: the new units start with zero fan-out, so "
              "it flies exactly as before), and trains on on its own mix with a fresh optimizer at 10^-4: the broad-mix "
              "policies fail whole tracks of the element kinds they train on, and one 128 × 128 network for every "
              "layout may be what limits them. Both development sets, 25 runs per track, seed 0 (`docs/ablation_wide_ft/`):")

WIDE_TEXT = ("After 10^7 env-steps the wider policy flies both development sets as the one it grew from (76.3 % and "
             "57.9 % against 76.0 % and 57.6 %): at the source's action std of 0.014 and a learning rate the adaptive "
             "schedule held at 1-8·10^-5 after the first update (at 10^-4, a KL of 0.63), the new units had not changed "
             "what it flies. It ran at a median of 9,300 env-steps/s on one thread beside a second run (the 5·10^8 run "
             "at 128 × 128: 28,000 at its end), and was stopped there; a 128 × 128 "
             "control of the same continuation was not run. Not adopted; no test-set evaluation.")


def wider_networks() -> list[str]:
    return continuation("Wider networks", WIDE_INTRO, WIDE_TEXT, START_5E8, "ablation_wide_ft", "256 × 256")


OPENING_INTRO = ("`generalist_state_opening_ft.yaml` trains the committed 5·10^8 generalist on for 2·10^7 env-steps on "
                 "its own mix with the reward that made the SplitS specialists faster "
                 "(`env.reward.progress_to: opening`, `gate_pass: 0`; `models/st_splits_opening/`), its action std set "
                 "to 0.05 (from 0.014), learning rate 10^-4: whether its core-track laps come nearer the specialists'. "
                 "Both development sets and the four core tracks (`agileflight eval --tracks configs/testset/{splits,"
                 "figure8,bigs,kidney}.yaml`, the source flown the same way), 25 runs per track, seed 0 "
                 "(`docs/ablation_opening_ft/`); fastest laps [s]:")

OPENING_TEXT = ("Toward the openings the generalist gains little: after 2·10^7 env-steps Figure8 and Kidney are 0.02 s "
                "and 0.06 s faster, SplitS and BigS 0.04 s and 0.02 s slower, and it flies fewer development-set runs "
                "(a mean of 64.4 % against 66.8 %). Not adopted; no test-set evaluation.")


def opening_reward() -> list[str]:
    ft = ROOT / "docs" / "ablation_opening_ft"
    rows = [(*START_5E8, ft / "eval_source_core.json"),
            *[(f"toward the openings, {steps_label(m)} env-steps after it", path, ft / f"eval_step_{m:04d}M_dev8.json",
               ft / f"eval_step_{m:04d}M_core.json") for m, path in snapshots(ft, "dev7")]]
    lines = ["| checkpoint | seed 7 success | seed 8 success | mean success | " + " | ".join(CORE) + " |",
             "|---" * (4 + len(CORE)) + "|"]
    for label, a, b, core in rows:
        if not (a.is_file() and b.is_file() and core.is_file()):
            continue
        ra, rb = json.loads(a.read_text()), json.loads(b.read_text())
        laps = core_laps(json.loads(core.read_text())["tracks"])
        lines.append(f"| {label} | {ra['success_rate']:.1%} | {rb['success_rate']:.1%} | "
                     f"{(ra['success_rate'] + rb['success_rate']) / 2:.1%} | " + " | ".join(laps) + " |")
    if len(lines) < 4:
        return []
    return ["", "### The reward toward the openings", "", OPENING_INTRO, "", *lines, "", OPENING_TEXT]


REPLAY_FT_INTRO = ("`generalist_state_replay_ft.yaml` continues the committed 5·10^8 generalist for 2·10^7 env-steps "
                   "with failed-track replay as above (probability 0.3, at most 3 times), a fresh optimizer at 10^-4 and a "
                   "fresh task set; both development sets decide. 25 runs per track, seed 0 (`docs/ablation_replay_ft/`):")

REPLAY_FT_TEXT = ("From the end of the run replay does not lift the development sets: a mean of 64.5 % and 64.7 % after "
                  "10^7 and 2·10^7 env-steps against the start's 66.8 %. Not adopted; no test-set evaluation.")


def replay_from_the_end() -> list[str]:
    return continuation("Failed-track replay from 5·10^8", REPLAY_FT_INTRO, REPLAY_FT_TEXT, START_5E8,
                        "ablation_replay_ft", "with replay")


CRASH_FT_INTRO = ("`generalist_state_crash_ft.yaml` trains the committed 5·10^8 generalist on with three times the crash "
                  "penalty (-12 instead of the paper's -4), nothing else changed, continuing the run's full state "
                  "(optimizer, learning rate, task set and slots: `checkpoints/latest.pt` is `models/generalist_state/"
                  "model.pt`, then `--resume`): a policy that pays more for a crash might keep more margin in the turn "
                  "onto a gate it has never seen. Both development sets, 25 runs per track, seed 0 "
                  "(`docs/ablation_crash_ft/`):")

CRASH_FT_TEXT = ("A higher crash penalty does not buy margin where the policy lacks it: after 10^7 to 3·10^7 env-steps the "
                 "two sets average 64.5 %, 65.2 % and 64.5 % against the start's 66.8 %, the racing elements and Lissajous "
                 "figures about where they were. Stopped at 3.25·10^7 env-steps; not adopted, no test-set evaluation.")


def crash_penalty() -> list[str]:
    return continuation("Three times the crash penalty", CRASH_FT_INTRO, CRASH_FT_TEXT, START_5E8, "ablation_crash_ft",
                        "crash -12")


def far_side() -> list[str]:
    """Development-set success of the committed generalist by gates entered from the far side, beside the
    same on its own training mix (docs/far_side/, written by scripts/far_side.py)."""
    d = ROOT / "docs" / "far_side"
    dev_path, own_path = d / "generalist_state_dev.json", d / "generalist_state_own.json"
    if not (dev_path.is_file() and own_path.is_file()):
        return []
    dev, own = json.loads(dev_path.read_text()), json.loads(own_path.read_text())
    lines = ["", "### Gates entered from the far side", "",
             "A gate is entered from its far side when it faces away from the way to it from the gate before "
             "(`tracks.geometry.far_side_entries`; docs/tracks.md, \"Turnarounds\"). The committed generalist's "
             "success on the 72 generated tracks of both development sets (its 5·10^8 evaluations above), and on 20 "
             "fresh tracks of each kind of its own training mix (`python scripts/own_distribution.py "
             "models/generalist_state/model.pt --count 20 --json docs/far_side/own_distribution.json "
             "--save-tracks DIR`, 10 runs each), grouped by how many such gates a track has (`python scripts/far_side.py "
             "--set EVAL_JSON TRACKS ...`, `docs/far_side/`):", "",
             "| gates entered from the far side | development sets: tracks | success | own training mix: tracks | success |",
             "|---|---|---|---|---|"]
    for name, g in dev["groups"].items():
        o = own["groups"][name]
        pct = lambda x: "-" if x is None else f"{x:.1%}"  # noqa: E731
        lines.append(f"| {name} | {g['tracks']} | {pct(g['success'])} | {o['tracks']} | {pct(o['success'])} |")
    mix = dev["mix"]["shares"]
    lines += ["", "On the development sets the failures gather on those tracks: "
              f"{dev['groups']['none']['success']:.0%} success without such a gate, "
              f"{dev['groups']['one']['success']:.0%} with one. Far-side gates are not rare in training "
              f"(tracks with one, {dev['mix']['count']} per kind from the validation stream: "
              + ", ".join(f"{k} {v:.0%}" for k, v in mix.items())
              + "), and on its own mix the policy flies those as well as the rest. Three of the failing ones flown "
              "with `agileflight eval --plot` (seed 7's fourier-05 and lissajous-06, seed 8's lissajous-05) show the "
              "far-side gate a metre or two beside the way in, on the way back from a lobe's apex, and the drone "
              "hitting its frame as it turns round it. The turnaround corner "
              "(docs/tracks.md) makes that element" + turnarounds_flown(d / "generalist_state_turnarounds.json") + "."]
    return lines


def turnarounds_flown(path: Path) -> str:
    """How the committed generalist flies the all-turnaround tracks, as a clause ('' before they were flown)."""
    if not path.is_file():
        return ""
    ta = json.loads(path.read_text())
    return (f": with every corner a turnaround ({len(ta['tracks'])} tracks, `agileflight tracks generate "
            "--generator elements_loops --count 20 --seed 0 --out DIR --set \"corner_weights=[0,0,0,0,0,1]\"`, "
            f"{ta['runs']} runs each, seed {ta['seed']}), the committed generalist flies "
            f"{ta['success_rate']:.1%} of the runs (S_pw {ta['s_pw']:.4f}, `docs/far_side/{path.name}`)")


TURNAROUND_FT_INTRO = ("`generalist_state_turnaround_ft.yaml` trains the committed 5·10^8 generalist on with turnarounds in "
                       "its hairpin and loop kinds (`corner_weights`: 15 % of the corners of `elements_wide`, 25 % of "
                       "`elements_loops`), continuing the run's full state as above. Both development sets, 25 runs per "
                       "track, seed 0, and the 20 all-turnaround tracks above, 10 runs each (`docs/ablation_turnaround_ft/`):")


def turnaround_ft() -> list[str]:
    start_path = ROOT / "docs" / "far_side" / "generalist_state_turnarounds.json"
    if not start_path.is_file():
        return []
    start = json.loads(start_path.read_text())
    flown = [(m, json.loads(p.read_text())) for m, p in snapshots(ROOT / "docs" / "ablation_turnaround_ft", "turnarounds")]
    text = ("The continuation hardly learns the element: on the all-turnaround tracks "
            + ", ".join(f"{r['success_rate']:.1%} after {steps_label(m)}" for m, r in flown)
            + f" env-steps against the start's {start['success_rate']:.1%}, and the development sets stay where they "
            "were. At the end of its run the policy's action std is 0.014 and its learning rate 6-9·10^-5: it "
            "changes slowly whatever it is shown. Stopped at 3.05·10^7 env-steps; not adopted, no test-set "
            "evaluation.")
    return continuation("Turnarounds from 5·10^8", TURNAROUND_FT_INTRO, text, START_5E8, "ablation_turnaround_ft",
                        "with turnarounds")


def from_scratch() -> list[str]:
    """One change against the three together, from scratch: both development sets per snapshot
    (docs/<folder>/eval_step_<N>M_dev{7,8}.json), the three together's 5·10^7 snapshot first (seed 7 only:
    its seed-8 evaluation was not made and the checkpoint is gone)."""
    runs = []
    for folder, label in (("ablation_body_broad_plus_wide", "256 × 256"),
                          ("ablation_body_broad_plus_turnaround", "turnarounds")):
        docs = ROOT / "docs" / folder
        runs += [(f"{label} at {steps_label(m)}", path, docs / f"eval_step_{m:04d}M_dev8.json")
                 for m, path in snapshots(docs, "dev7")]
    if not runs:
        return []
    table = two_dev_table([("the three together: `generalist_state_body_broad_plus.yaml` at 5·10^7",
                            PLUS / "eval_final_dev7.json", None),
                           ("the same at 5·10^8 (`models/generalist_state/`)", *START_5E8[1:]), *runs])
    return ["", "### Wider networks and turnarounds from the start", "", FROM_SCRATCH_INTRO, "", *table, "",
            FROM_SCRATCH_TEXT]


FROM_SCRATCH_INTRO = ("Two runs from scratch, each one change against `generalist_state_body_broad_plus.yaml` at its seed "
                      "and budget: 256 × 256 hidden units in actor and critic "
                      "(`generalist_state_body_broad_plus_wide.yaml`) and turnarounds in the hairpin and loop kinds as "
                      "above (`generalist_state_body_broad_plus_turnaround.yaml`). Both development sets, 25 runs per "
                      "track, seed 0:")

FROM_SCRATCH_TEXT = (
    "The wider networks fly more of the development sets than any checkpoint before them: at 5·10^7 and 6·10^7 "
    "env-steps the 256 × 256 run averages 69.4 % and 72.4 % on the two, above every snapshot of the 5·10^8 run at "
    "128 × 128 flown on both (65.5-69.2 %, the most at 1.9·10^8), and at 5·10^7 on seed 7 75.9 % against 74.7 %. On the "
    "tracks with a gate entered from its far side the 6·10^7 snapshot flies 53.9 % of the runs against the committed "
    "model's 38.1 % (87.7 % and 87.8 % on the rest; `docs/far_side/wide_0060M_dev.json`). At 7·10^7, 8·10^7 and 9·10^7 it falls back to 66.5 %, 68.0 % and 68.0 %: "
    "successive snapshots move by several points, as the 128 × 128 run's do. On the test sets (25 runs per track, seed 0, "
    "`docs/ablation_body_broad_plus_wide/eval_step_0060M_testset*.json`) the 6·10^7 snapshot, the development pick, "
    "flies 93.6 % in family (S_pw 0.2630, all 40 tracks) and 68.4 % out of family (S_pw 0.1724, 28 of 40; published 47 %, "
    "elements 72 %, Fourier 88 %, Lissajous 38 %, polygon 85 %) against the committed model's 97.2 % and 70.4 %, with laps "
    "as fast on the core tracks (SplitS 6.24 s, Figure8 4.36 s, BigS 5.62 s, Kidney 3.60 s against 6.18, 4.38, 5.58 and "
    "3.76 s) after an eighth of its env-steps: not better yet, and the candidate to train on to 5·10^8 (`agileflight train "
    "configs/experiments/generalist_state_body_broad_plus_wide.yaml threads=1 snapshot_every=10000000 "
    "total_env_steps=500000000 --resume`; at about 10^4 env-steps/s on one thread, some 12 hours). Turnarounds from "
    "the start teach the element (44.5 % of the all-turnaround tracks at 5·10^7, against 17.5 % for the committed "
    "model) but not the figures' far-side gates (42.9 % on the development tracks with one, `docs/far_side/turnaround_0050M_dev.json`) and cost the rest: "
    "63.7 % on seed 7 against the three together's 74.7 % at the same budget, the racing elements 57 % and 33 % on the "
    "two sets. Not adopted.")


def one_change(folder: str, label: str, config: str, title: str, intro: str, text: str) -> list[str]:
    """A 5·10^7 run that changes one thing against generalist_state_body_broad seed 0."""
    return later_stage(folder, label, config, "5·10^7 env-steps", title,
                       intro + " Same seed, budget and validation set as `generalist_state_body_broad.yaml` at 5·10^7.",
                       text, compare=BODY_BROAD_5E7)


def broad_mix() -> list[str]:
    """The broad training mix from scratch, in the body and the world frame, against the
    body-frame row (the paper's tracks) and that row continued on the broad mix."""
    abl, docs = ROOT / "docs" / "ablations", ROOT / "docs"
    rows = [STAGE2,
            ("body frame, the paper's tracks: `generalist_state_body_frame.yaml` seed 0, final", abl,
             "generalist_state_body_frame_s0_final"),
            ("the same continued on the broad mix: `generalist_state_body_loops.yaml`, stopped", docs / "ablation_body_loops",
             "eval_stopped"),
            ("world frame, broad mix: `generalist_state_broad.yaml`, validation pick", docs / "ablation_broad",
             "eval_best_val_testset"),
            ("world frame, broad mix: `generalist_state_broad.yaml`, final", docs / "ablation_broad", "eval_final_testset"),
            *BODY_BROAD_5E7,
            ("body frame, broad mix: `generalist_state_body_broad.yaml` seed 1, validation pick", abl,
             "generalist_state_body_broad_s1"),
            ("body frame, broad mix: `generalist_state_body_broad.yaml` seed 1, final (5·10^7)", abl,
             "generalist_state_body_broad_s1_final")]
    table = stage_table(rows)
    if not table:
        return []
    return ["", "## The broad mix in the body frame", "", BROAD_INTRO, "", *table, "", BROAD_TEXT]


def crash_sites() -> list[str]:
    """Where a generalist crashes on a development set of out-of-family tracks (docs/crash_sites/, written by
    scripts/crash_sites.py): how many flights hit the frame of the gate they fly at, how far off its centre and
    how far off its pass direction they were flying."""
    path = ROOT / "docs" / "crash_sites" / "generalist_state_body_broad_dev7.json"
    if not path.is_file():
        return []
    r = json.loads(path.read_text())
    frame = [s for s in r["sites"] if s["crash"] == "gate" and abs(s["along_m"]) < 0.5]
    if not frame:
        return []
    off = sorted(max(s["across_m"], abs(s["above_m"])) for s in frame)  # the opening is square: the larger offset
    angle = sorted(s["angle_to_pass_deg"] for s in frame)
    wide = sum(a > 45 for a in angle)
    med = lambda v: v[len(v) // 2]  # noqa: E731
    return ["", "## Where the body-frame generalist crashes", "",
            f"`models/generalist_state_body_broad/` flown once per track, deterministically from its start, on the 36 "
            f"family tracks of a development set drawn like the out-of-family test set with another seed (`agileflight "
            f"tracks testset --family oof --seed 7 --out DEV`, then `python scripts/crash_sites.py "
            f"models/generalist_state_body_broad/model.pt DEV/oof-*.yaml --json {path.relative_to(ROOT)}`; neither "
            f"test set, and nothing was selected on it). {len(r['sites'])} of {r['tracks']} flights crash, "
            f"{len(frame)} of them into the frame of the gate they fly at, within 0.5 m of its plane: "
            f"{off[0]:.2f}-{off[-1]:.2f} m off its centre across or up at the last step before the crash (median "
            f"{med(off):.2f}; the square opening's half-width is 0.75 m, the drone's collision radius 0.15 m), flying {angle[0]:.0f}-{angle[-1]:.0f}° off its pass direction (median "
            f"{med(angle):.0f}°; more than 45° in {wide}). The policy does not lose the track: it reaches the next gate "
            "late in a turn onto it, still flying across its opening, and clips the frame: the failures point at that "
            "turn onto a gate within a few metres of it, not at gates the policy cannot find."]


# docs/own_distribution/<stem>.json: the label of each checkpoint flown, in the table's order
OWN_DISTRIBUTION = (("body_broad_0020M", "`generalist_state_body_broad.yaml` seed 0, step_0020M.pt"),
                    ("body_broad_0050M", "`generalist_state_body_broad.yaml` seed 0, step_0050M.pt"),
                    ("body_broad_0120M", "`generalist_state_body_broad.yaml` seed 0, step_0120M.pt"),
                    ("body_broad_cap_final", "`generalist_state_body_broad_cap.yaml`, final"),
                    ("body_broad_dives_final", "`generalist_state_body_broad_dives.yaml`, final"),
                    ("body_broad_clearance_final", "`generalist_state_body_broad_clearance.yaml`, final"))


def own_distribution() -> list[str]:
    """How the broad-mix checkpoints fly fresh tracks of their own training mix (docs/own_distribution/,
    written by scripts/own_distribution.py): success per generator kind, and how many tracks each
    checkpoint fails that another one flies."""
    d = ROOT / "docs" / "own_distribution"
    found = [(label, json.loads((d / f"{stem}.json").read_text()), stem) for stem, label in OWN_DISTRIBUTION
             if (d / f"{stem}.json").is_file()]
    if not found:
        return []
    kinds = list(found[0][1]["kinds"])
    r0 = found[0][1]
    lines = ["", "## How the broad mix flies its own training distribution", "",
             f"Fresh tracks of every kind of the run's own training mix, with its generator overrides: {r0['count']} "
             f"per kind from the training stream at seeds {r0['seed']}-{r0['seed'] + r0['count'] - 1} (a 5·10^7 run "
             f"draws about 4,000 from seed 0 on; no test track), {r0['runs']} runs each, start jitter seed "
             f"{r0['eval_seed']} (`python scripts/own_distribution.py CKPT --json docs/own_distribution/<name>.json`). "
             "The dives run's element kinds have their split-S pairs lower, so its element tracks are not the others'. "
             "Success per kind:", "",
             "| checkpoint | env-steps | " + " | ".join(kinds) + " | all | S_pw |", "|---" * (len(kinds) + 4) + "|"]
    for label, r, _ in found:
        lines.append(f"| {label} | {r['env_steps']:.3g} | " + " | ".join(f"{r['kinds'][k]['success_rate']:.0%}"
                                                                       for k in kinds)
                     + f" | {r['success_rate']:.1%} | {r['s_pw']:.4f} |")
    same = [(label, r) for label, r, stem in found if "dives" not in stem]  # the same tracks
    per_track: dict[str, list[float]] = {}
    for _, r in same:
        for t in r["tracks"]:
            per_track.setdefault(t["name"], []).append(t["success_rate"])
    never = sorted(n for n, v in per_track.items() if max(v) == 0)
    flips = sorted(n for n, v in per_track.items() if max(v) >= 0.5 and min(v) == 0)
    binary = sum(x in (0.0, 1.0) for v in per_track.values() for x in v) / sum(len(v) for v in per_track.values())
    spline = [r["kinds"][k]["success_rate"] for _, r in same for k in kinds if k.startswith("spline")]
    element = [r["kinds"][k]["success_rate"] for _, r in same for k in kinds if k.startswith("elements")]
    lines += ["", f"The policies fail the kinds they train on: across the {len(same)} checkpoints that flew the same "
              f"tracks, the spline kinds succeed in {min(spline):.0%}-{max(spline):.0%} of the runs and the racing "
              f"element kinds in {min(element):.0%}-{max(element):.0%}. A track is flown in all runs or in none "
              f"({binary:.0%} of the track-and-checkpoint pairs), and which tracks fail changes from checkpoint to "
              f"checkpoint: {len(flips)} of the {len(per_track)} tracks are flown in at least half the runs by one "
              f"checkpoint and in none by another ({', '.join(flips)}); {len(never)} are flown by none "
              f"({', '.join(never) if never else '-'}). More env-steps of one run do not close it (2·10^7, 5·10^7 and "
              "1.2·10^8 above). Most failed tracks are flyable by this policy class, since some checkpoint flies them; "
              "whether the failures of one checkpoint are the noise of its last updates is what averaging late "
              "snapshots (`python scripts/average_checkpoints.py`) would show, and whether the four tracks no "
              "checkpoint flies are flyable at all, a specialist trained on each (`--save-tracks`); neither has "
              "been run yet."]
    return lines


def fine_tuning(results: dict[str, dict[str, dict]]) -> list[str]:
    """Per core track: the generalist zero-shot, fine-tuned and the specialist (each on that
    track, 25 runs, seed 0), and the env-steps to reach the specialist (docs/fine_tune_convergence.json)."""
    conv_path = ROOT / "docs" / "fine_tune_convergence.json"
    conv = {r["track"]: r for r in json.loads(conv_path.read_text())} if conv_path.is_file() else {}
    g = {t["name"]: t for t in results.get("generalist_state_spline", {}).get("testset", {}).get("tracks", [])}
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


# The paper's ablation rows (its Tables 2-4 and section "Results"): (experiment, label, paper figure).
ABLATION_ROWS = (
    ("generalist_state_paper", "Kalman switching (main)", "S_pw 0.1652, success 69.8 %"),
    ("generalist_state_spearman", "Spearman switching", "+10.29 % S_pw over never"),
    ("generalist_state_random_switch", "random switching", "−2.96 % S_pw against never"),
    ("generalist_state_no_switch", "never switch", "the baseline of the switching rows"),
    ("generalist_state_uniform_gen", "uniform generator", "S_pw 0.08069 (2.05× below the informed 0.1652)"),
    ("generalist_state_l2_0", "L2 0", "below 1e-5"),
    ("generalist_state_l2_1e-4", "L2 1e-4", "below 1e-5 (harmful)"),
    ("generalist_state_lstm", "LSTM actor", "−13.40 % S_pw against the MLP"),
    ("eap", "Environment as Policy", "S_pw 0.0222, success 2.4 %"),
    ("generalist_state_no_random_start", "Kalman, `random_start_gate: 0`", "the paper's setting"),
    ("generalist_state_body_frame", "Kalman, `observation_frame: body`", "the paper's is in the world frame"),
    ("models/st_splits", "single track (SplitS)", "a specialist flies no other track"),
)
# Rows that change one setting of the main row: (experiment, what it asks, the main row's setting, the row's).
SETTINGS = (
    ("generalist_state_no_random_start", "Where training episodes start", "`random_start_gate: 0.5`",
     "with every episode at gate 0 as in the paper"),
    ("generalist_state_body_frame", "The observation's frame", "the paper's world frame",
     "with the state observation in the body frame"),
)
# The paper's directions: row a's in-family S_pw against row b's, and the sign it reports.
ABLATION_CLAIMS = (
    ("generalist_state_paper", "generalist_state_no_switch", +1, "Kalman above never (+10.27 %)"),
    ("generalist_state_spearman", "generalist_state_no_switch", +1, "Spearman above never (+10.29 %)"),
    ("generalist_state_random_switch", "generalist_state_no_switch", -1, "random below never (−2.96 %)"),
    ("generalist_state_uniform_gen", "generalist_state_paper", -1, "uniform below informed (2.05×)"),
    ("generalist_state_l2_0", "generalist_state_paper", -1, "L2 0 below 1e-5"),
    ("generalist_state_l2_1e-4", "generalist_state_paper", -1, "L2 1e-4 below 1e-5"),
    ("generalist_state_lstm", "generalist_state_paper", -1, "LSTM below MLP (−13.40 %)"),
    ("eap", "generalist_state_paper", -1, "EaP far below the generalist"),
    ("models/st_splits", "generalist_state_paper", -1, "a specialist far below the generalist on unseen tracks"),
)


SPREAD = "within the seeds' spread"  # a difference no larger than the seeds' own half-range


def _direction(a: list[float], b: list[float], sign: int) -> tuple[str, str]:
    """Row a's S_pw per seed against row b's: ("mean a against mean b (±x %)", whether a - b has the
    sign the paper reports). A difference inside the seeds' spread is no evidence either way, nor is one seed."""
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    spread = max((max(v) - min(v)) / 2 for v in (a, b))
    if min(len(a), len(b)) < 2:
        verdict = "not yet: one seed"
    elif abs(ma - mb) <= spread:
        verdict = SPREAD
    else:
        verdict = "yes" if (ma - mb) * sign > 0 else "no"
    return f"{ma:.4f} against {mb:.4f} ({(ma / mb - 1) * 100:+.1f} %)", verdict


def _tally(verdicts: list[str]) -> str:
    """'2 hold, 1 is reversed beyond the seeds' spread, 4 are within it, 2 wait for a run or a second seed'."""
    held, reversed_, within = (verdicts.count(v) for v in ("yes", "no", SPREAD))
    pending = len(verdicts) - held - reversed_ - within
    return (f"{_n(held, 'holds', 'hold')}, {_n(reversed_, 'is', 'are')} reversed beyond the seeds' spread, "
            f"{_n(within, 'is', 'are')} within it" + (f", {_n(pending, 'waits', 'wait')} for a run or a second seed"
                                                     if pending else ""))


def _n(count: int, one: str, many: str) -> str:
    """'1 holds', '2 hold'."""
    return f"{count} {one if count == 1 else many}"


def _ablation_seeds(name: str, checkpoint: str = "") -> list[dict]:
    """docs/ablations/<name>_s<seed><checkpoint>.json, one per seed: the validation-picked checkpoint
    (checkpoint "") or the final one ("_final"); for a committed model (models/<model>), its own
    eval_testset.json and eval_testset_oof.json (its config's seed), then the further seeds of
    docs/ablations/<model>_s<seed>.json. Each, read by _both_sets: {set name: that set's
    summary, env_steps, tracks: every track's row (core tracks are in-family)}."""
    d = ROOT / "docs" / "ablations"
    pairs = [_both_sets(ROOT / name, "eval_testset")] if name.startswith("models/") else []
    name = name.removeprefix("models/")
    pairs += [_both_sets(d, p.stem) for p in sorted(d.glob(f"{name}_s*{checkpoint}.json"))
              if p.stem.removeprefix(f"{name}_s").removesuffix(checkpoint).isdigit()]
    return [{"testset": a, "testset_oof": b, "env_steps": a.get("env_steps", 0), "tracks": a["tracks"] + b["tracks"]}
            for a, b in filter(None, pairs)]


def _mean_spread(values: list[float], fmt: str) -> str:
    if not values:
        return "-"
    m = sum(values) / len(values)
    if len(values) == 1:
        return f"{m:{fmt}}"
    return f"{m:{fmt}} ± {(max(values) - min(values)) / 2:{fmt}}"


def ablations() -> list[str]:
    """Every ablation row that has run: both test sets as mean ± half-range over seeds, the paper's figure,
    and whether the paper's direction holds here (docs/ablations/, written by agileflight experiment eval)."""
    lines = ["| row | experiment | seeds | env-steps | in-family S_pw | in-family success | out-of-family S_pw | "
             "out-of-family success | paper |", "|---|---|---|---|---|---|---|---|---|"]
    spw: dict[str, dict[str, list[float]]] = {}  # row -> test set -> S_pw per seed
    missing = []
    for name, label, paper in ABLATION_ROWS:
        seeds = _ablation_seeds(name)
        if not seeds:
            missing.append(f"`{name}`")
            continue
        spw[name] = {k: [s[k]["s_pw"] for s in seeds] for k in ("testset", "testset_oof")}
        cells = [_mean_spread([s[k][m] for s in seeds], f) for k in ("testset", "testset_oof")
                 for m, f in (("s_pw", ".4f"), ("success_rate", ".1%"))]
        steps = sum(x["env_steps"] for x in seeds) / len(seeds)
        lines.append(f"| {label} | `{name}` | {len(seeds)} | {steps:.3g} | " + " | ".join(cells) + f" | {paper} |")
    lines += ["", "| the paper's direction | here (in-family S_pw, mean over seeds) | holds | out-of-family S_pw | "
              "holds out of family |", "|---|---|---|---|---|"]
    verdicts, oof_verdicts = [], []
    for a, b, sign, text in ABLATION_CLAIMS:
        if a not in spw or b not in spw:
            lines.append(f"| {text} | not run yet | - | - | - |")
            verdicts.append("not run yet")
            oof_verdicts.append("not run yet")
            continue
        cells = [_direction(spw[a][k], spw[b][k], sign) for k in ("testset", "testset_oof")]
        lines.append(f"| {text} | " + " | ".join(f"{c} | {v}" for c, v in cells) + " |")
        verdicts.append(cells[0][1])
        oof_verdicts.append(cells[1][1])
    lines += ["", f"Of the paper's {len(verdicts)} directions, in family {_tally(verdicts)}; out of family "
              f"{_tally(oof_verdicts)} (within the spread: no evidence either way at this budget and number of seeds)."]
    if eap := eap_laps():
        lines += ["", eap]
    for other, title, main_is, other_is in SETTINGS:
        if effect := against_main(other, title, main_is, other_is):
            lines += ["", effect]
    if laps := final_laps("generalist_state_body_frame"):
        lines += ["", laps]
    if missing:
        lines += ["", "Not run yet: " + ", ".join(missing) + "."]
    return lines


def against_main(other: str, title: str, main_is: str, other_is: str, main: str = "generalist_state_paper") -> str:
    """The main row against a row that changes one setting of it: both test sets, mean over seeds.
    main_is / other_is: what the setting is in each, as the sentence names it."""
    m, w = _ablation_seeds(main), _ablation_seeds(other)
    if not m or not w:
        return ""

    def mean(seeds, key, metric):
        return sum(x[key][metric] for x in seeds) / len(seeds)
    parts = []
    for key, name in (("testset", "in-family"), ("testset_oof", "out-of-family")):
        a, b = mean(m, key, "s_pw"), mean(w, key, "s_pw")
        parts.append(f"{name} S_pw {a:.4f} against {b:.4f} ({(a / b - 1) * 100:+.1f} %), success "
                     f"{mean(m, key, 'success_rate'):.1%} against {mean(w, key, 'success_rate'):.1%}")
    return (f"{title}: the main row ({main_is}, {len(m)} seeds) against the same {other_is} (`{other}`, {len(w)} "
            f"seed{'s' if len(w) > 1 else ''}): " + "; ".join(parts) + ".")


def final_laps(row: str, main: str = "generalist_state_paper") -> str:
    """A row's final checkpoints (docs/ablations/<row>_s<seed>_final.json) on both test sets and the core
    tracks' fastest laps, beside the main row's finals: whether the validation pick left speed behind."""
    r, m = _ablation_seeds(row, "_final"), _ablation_seeds(main, "_final")
    if not r or not m:
        return ""

    def summary(seeds):
        cells = [f"{sum(x[k][q] for x in seeds) / len(seeds):{fmt}}" for k in ("testset", "testset_oof")
                 for q, fmt in (("s_pw", ".4f"), ("success_rate", ".1%"))]
        laps = []
        for c in CORE:
            v = [t["fastest_lap_s"] for x in seeds for t in x["tracks"] if t["name"] == c and t["success_rate"] > 0]
            laps.append(f"{c} " + (f"{min(v):.2f}-{max(v):.2f} s" if len(v) > 1 else f"{v[0]:.2f} s" if v else "not flown"))
        return f"in-family {cells[0]} / {cells[1]}, out-of-family {cells[2]} / {cells[3]}, fastest laps " + ", ".join(laps)
    return (f"The final checkpoints (5·10^7 env-steps), mean over seeds: `{row}` ({len(r)} seed"
            f"{'s' if len(r) > 1 else ''}) {summary(r)}; the main row ({len(m)} seeds) {summary(m)}.")


def eap_laps(eap: str = "eap", main: str = "generalist_state_paper") -> str:
    """EaP's fastest laps on the in-family set's core tracks against the main row's, on the core
    tracks both complete (mean over seeds of each seed's fastest lap); the paper: 37.73 % slower."""
    def laps(seeds: list[dict]) -> dict[str, float]:
        out = {}
        for c in CORE:
            v = [t["fastest_lap_s"] for x in seeds for t in x["tracks"]
                 if t["name"] == c and t["success_rate"] > 0]
            if v:
                out[c] = sum(v) / len(v)
        return out
    e, m = _ablation_seeds(eap), _ablation_seeds(main)
    if not e or not m:
        return ""
    le, lm = laps(e), laps(m)
    both = [c for c in CORE if c in le and c in lm]
    text = f"EaP completes {len(le)} of the {len(CORE)} core tracks" + (f" ({', '.join(le)})" if le else "")
    if both:
        slower = sum(le[c] / lm[c] - 1 for c in both) / len(both) * 100
        text += (f"; on {', '.join(both)} its fastest laps are {slower:+.1f} % longer on average than the main row's "
                 "(" + ", ".join(f"{le[c]:.2f} s / {lm[c]:.2f} s" for c in both) + ")")
    return text + ". The paper: 37.73 % slower than the generalist on the three core tracks it completes."


def validation_agreement() -> list[str]:
    """Does validation pick the better checkpoint? Every run whose validation pick and final
    checkpoint were both flown on the two test sets (docs/ablations/<row>_s<seed>.json and
    _final.json; docs/ablation_*/eval_best_val_testset*.json and eval_final_testset*.json):
    the two checkpoints' S_pw on each set, and on which the pick is the better one, the mean of
    both sets included (val_score, which picks, is the mean of the validation set's two parts)."""
    abl, runs = ROOT / "docs" / "ablations", []
    for pick in sorted(abl.glob("*_s[0-9]*.json")):
        # a run without validation (the specialist's) has its final checkpoint as its pick: nothing to compare
        if (not pick.stem.endswith("_final") and (abl / f"{pick.stem}_final.json").is_file()
                and not json.loads(pick.read_text())["checkpoint"].endswith("latest.pt")):
            runs.append((f"`{pick.stem}`", abl, pick.stem, f"{pick.stem}_final"))
    for d in sorted((ROOT / "docs").glob("ablation_*")):
        if (d / "eval_best_val_testset.json").is_file() and (d / "eval_final_testset.json").is_file():
            runs.append((f"`docs/{d.name}/`", d, "eval_best_val_testset", "eval_final_testset"))
    if not runs:
        return []
    lines = ["| run | pick at [M env-steps] | pick: in-family / out-of-family S_pw | final | pick better: in-family, "
             "out-of-family, mean |", "|---|---|---|---|---|"]
    better, gains = {"in": 0, "oof": 0, "mean": 0}, []
    for label, folder, pick_stem, final_stem in runs:
        (pa, pb), (fa, fb) = _both_sets(folder, pick_stem), _both_sets(folder, final_stem)
        wins = {"in": pa["s_pw"] > fa["s_pw"], "oof": pb["s_pw"] > fb["s_pw"],
                "mean": pa["s_pw"] + pb["s_pw"] > fa["s_pw"] + fb["s_pw"]}
        for k, won in wins.items():
            better[k] += won
        gains.append((pa["s_pw"] + pb["s_pw"] - fa["s_pw"] - fb["s_pw"]) / 2)
        lines.append(f"| {label} | {pa['env_steps'] / 1e6:.1f} of {fa['env_steps'] / 1e6:.1f} | {pa['s_pw']:.4f} / "
                     f"{pb['s_pw']:.4f} | {fa['s_pw']:.4f} / {fb['s_pw']:.4f} | "
                     + ", ".join("yes" if wins[k] else "no" for k in ("in", "oof", "mean")) + " |")
    n = len(runs)
    return ["", "## Does validation pick the better checkpoint?", "", AGREEMENT_INTRO, "", *lines, "",
            f"Over {n} runs the validation pick is the better of the two on the in-family set in {better['in']}, on the "
            f"out-of-family set in {better['oof']}, on the mean of both in {better['mean']}. The pick's mean S_pw minus the "
            f"final's: median {sorted(gains)[n // 2]:+.5f}, from {min(gains):+.4f} to {max(gains):+.4f}. " + AGREEMENT_TEXT]


AGREEMENT_INTRO = ("Every run whose validation pick (`best_val.pt`) and final checkpoint were both flown on the two test "
                   "sets (25 runs per track, seed 0). Validation (`validation.every: 50`, 4 runs per track on 8 + 8 "
                   "tracks, 16 + 16 with `validation.scale: 2`) picks by the mean of its in-family and out-of-family "
                   "S_pw, so the mean of the two test sets is what it should rank like.")


AGREEMENT_TEXT = ("Validation at 4 runs on 16-32 tracks, then, does not rank a run's late checkpoints as the test sets "
                  "do; a larger validation set, or one flown with more runs, is what would have to show that it does.")


def ablation_figures() -> list[str]:
    """The figures of scripts/ablation_curves.py, where they have been drawn."""
    figs = ((ROOT / "docs" / "ablations" / "switching_curves.png",
             "Validation S_pw over training for the switching rules (the validation set, every 5·10^6 env-steps; "
             "never a test set):"),
            (ROOT / "docs" / "ablations" / "frame_curves.png",
             "Validation S_pw over training for the main row in the world frame and in the body frame:"),
            (ROOT / "docs" / "ablations" / "forgetting.png",
             "The forgetting run: success on each core track while the four are trained one after another:"))
    lines = []
    for path, text in figs:
        if path.is_file():
            lines += ["", f"{text} (`python scripts/ablation_curves.py`)", "",
                      f"![{path.stem}](ablations/{path.name})"]
    return lines


def forgetting(learned: float = 0.75) -> list[str]:
    """Per core track of the forgetting run (docs/ablations/curves/forgetting*.json, one per seed):
    when it was trained, when its validation success first reached `learned`, the last time it was
    at or above that, and its success at the end of the run, each seed's figure separated by /."""
    seeds = _curves_module().forgetting_seeds()
    if not seeds:
        return []
    from agileflight.training.config import load_train_config

    val = load_train_config(ROOT / "configs" / "experiments" / "forgetting.yaml").validation
    c = seeds[0][1]
    span, names = c["sequence_steps"], " / ".join(f"seed {k}" for k, _ in seeds)
    lines = ["", f"The forgetting run ({len(c['sequence'])} core tracks, {span / 1e6:.1f}·10^6 env-steps each, "
             f"`configs/experiments/forgetting.yaml`, {len(seeds)} seed{'s' if len(seeds) > 1 else ''}; validation "
             f"success of {val.runs} runs on each track every {val.every} iterations; 'learned' is a success of at "
             f"least {learned:.0%}; each cell {names}):", "",
             "| track | trained [M env-steps] | first learned | last learned | success at the end |", "|---|---|---|---|---|"]
    ends, fates = [], []
    for i, track in enumerate(c["sequence"]):
        first, last, final = [], [], []
        for _, run in seeds:
            v = run[f"val_track_{track}_success"]
            hits = [s for s, x in zip(run["env_steps"], v) if x is not None and x >= learned]
            first.append(f"{hits[0] / 1e6:.1f}M" if hits else "never")
            last.append(f"{hits[-1] / 1e6:.1f}M" if hits else "-")
            final.append(f"{v[-1]:.0%}")
        lines.append(f"| {track} | {i * span / 1e6:.1f}-{(i + 1) * span / 1e6:.1f} | {' / '.join(first)} | "
                     f"{' / '.join(last)} | {' / '.join(final)} |")
        end = [_last_three(run[f"val_track_{track}_success"]) for _, run in seeds]
        ends.append(f"{track} {' / '.join(f'{e:.0%}' for e in end)}")
        if i < len(c["sequence"]) - 1:  # the last track has no next one to be lost to
            fates.append((track, [forgetting_fate(run[f"val_track_{track}_success"], learned) for _, run in seeds]))
    return lines + ["", forgetting_verdict(fates, [k for k, _ in seeds])
                    + ". Success in the run's last three validations: " + ", ".join(ends) + "."]


def _last_three(success: list) -> float:
    v = [x for x in success if x is not None][-3:]
    return sum(v) / len(v) if v else 0.0


def forgetting_fate(success: list, learned: float = 0.75) -> str:
    """One earlier track in one seed of the forgetting run: 'never learned' (its validation success
    never reached `learned`), 'lost' (it did, and the run's last three validations average below
    0.5) or 'kept'."""
    if not any(x is not None and x >= learned for x in success):
        return "never learned"
    return "lost" if _last_three(success) < 0.5 else "kept"


def forgetting_verdict(fates: list[tuple[str, list[str]]], seeds: list[int]) -> str:
    """The paper's claim against each earlier track's fate per seed: it holds where every track a
    seed learned was lost; a track a seed never learned is no evidence either way."""
    learned = [(t, f) for t, per_seed in fates for f in per_seed if f != "never learned"]
    lost = sum(f == "lost" for _, f in learned)
    per_track = "; ".join(
        f"{t} " + (per_seed[0] + (" in every seed" if len(per_seed) > 1 else "") if len(set(per_seed)) == 1
                   else ", ".join(f"{f} in seed {k}" for k, f in zip(seeds, per_seed)))
        for t, per_seed in fates)
    verdict = ("cannot be checked" if not learned else "holds" if lost == len(learned)
               else "does not hold" if lost == 0 else "holds in part")
    return (f"The paper's claim (each earlier track is lost when the next one starts and never recovered) "
            f"{verdict} here: of the {len(learned)} times an earlier track was learned (track and seed), it was "
            f"lost {lost} time{'s' if lost != 1 else ''}: {per_track}")


def _curves_module():
    """scripts/ablation_curves.py, which reads the committed curves."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("ablation_curves", ROOT / "scripts" / "ablation_curves.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def opening_gap(results: dict) -> list[str]:
    """The SplitS gap against the specialist rewarded toward the openings, beside Table 1's."""
    try:
        (g,) = [t for t in results["generalist_state"]["testset"]["tracks"] if t["name"] == "splits"]
        (o,) = results["st_splits_opening"]["splits"]["tracks"]
        (c,) = results["st_splits"]["splits"]["tracks"]
    except KeyError:
        return []
    if not (g["success_rate"] and o["success_rate"] and c["success_rate"]):
        return []
    gap = lambda spec: 1 - spec / g["fastest_lap_s"]  # noqa: E731
    return ["", f"Table 1's specialists are trained with the paper's reward. Against the SplitS specialist rewarded "
                f"toward the gate openings (`models/st_splits_opening/`, {o['fastest_lap_s']:.3f} s, not the paper's "
                f"reward) the SplitS gap is {100 * gap(o['fastest_lap_s']):.1f} % instead of {100 * gap(c['fastest_lap_s']):.1f} %."]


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
              "The generalist (`models/generalist_state/`, the final checkpoint of the 5·10^8-env-step run) on "
              "the core tracks of the in-family test set against a single-track policy trained on each "
              "(`models/st_<track>/`, evaluated on its own track); both 25 runs, seed 0. The paper's figures come from "
              "its own simulator, drone and layouts: only the gap compares.",
              "", *lap_gap(results), *opening_gap(results)]
    if "generalist_state_spline" in results:
        lines += ["", "The generalist of the paper's configuration (`models/generalist_state_spline/`: the paper's "
                  "spline tracks, 10^8 env-steps) against the same specialists.", "",
                  *lap_gap(results, "generalist_state_spline")]
    if "generalist_state_body_broad" in results:
        lines += ["", "The interim body-frame generalist (`models/generalist_state_body_broad/`, the broad mix from "
                  "scratch) against the same specialists; a track it does not fly has no gap and is left out of the "
                  "mean.", "", *lap_gap(results, "generalist_state_body_broad")]
    lines += ["", "## Where training episodes start", "",
              "Both runs continue the 10^8-env-step snapshot of `configs/experiments/generalist_state.yaml` for "
              "5·10^7 env-steps with the same config and seed; they differ only in where training episodes start: a "
              "quarter of them from a random pose in front of a random gate (`env.random_start_pose: 0.25`, beside "
              "`random_start_gate: 0.25`), or half of them 2 m behind a random gate, facing it (`random_start_gate: 0.5`, "
              "the first stage's setting). The checkpoints are the runs' `step_0050M.pt`; 25 runs per track, seed 0.", "",
              *start_pose_ablation()]
    lines += later_stage(
        "ablation_min_std", "stage 3", "generalist_state_min_std.yaml", "10^8 env-steps of stage 3",
        "A floor on the action std",
        "Stage 2 (`generalist_state_any_start.yaml`) went flat on the validation set from about 10^8 env-steps on while "
        "its action std fell to 0.023. Stage 3 (`generalist_state_min_std.yaml`) continues its 2·10^8 snapshot with "
        "`network.min_std: 0.05` and nothing else changed.", MIN_STD_TEXT)
    lines += later_stage(
        "ablation_widened", "widened", "generalist_state_widened.yaml", "5·10^7 env-steps",
        "Hairpins and starts all round a gate",
        "`generalist_state_widened.yaml` continues the second stage's pick (`models/generalist_state_any_start/`) for "
        "5·10^7 env-steps with a quarter of the tracks from `elements_wide` (racing elements with hairpins and more "
        "tight corners, docs/tracks.md) and random start poses up to 15 m from a gate and up to 150° off its axis, so that some start behind it; its "
        "validation set is flown with 8 runs per track.", WIDENED_TEXT)
    lines += later_stage(
        "ablation_loops", "loops", "generalist_state_loops.yaml", "5·10^7 env-steps", "Loops",
        "`generalist_state_loops.yaml` continues the second stage's pick (`models/generalist_state_any_start/`) for "
        "5·10^7 env-steps with a quarter of the tracks from `elements_loops` (racing elements whose corners are mostly "
        "loops: a U-turn beyond one gate and back through another beside it, docs/tracks.md) and stage 2's start poses; its validation set is twice "
        "the default (`validation.scale: 2`, 16 + 16 tracks, 4 runs each).", LOOPS_TEXT)
    lines += later_stage(
        "ablation_uniform_mix", "uniform mix", "generalist_state_uniform_mix.yaml", "5·10^7 env-steps",
        "The uniform generator in the mix",
        "`generalist_state_uniform_mix.yaml` is the loops stage with a fifth of the tracks drawn by the paper's "
        "uniform generator (in place of spline tracks): gates anywhere in the arena with any heading, 74 % of their consecutive pairs turn-backs against "
        "17 % in `elements_loops` and 45 % in Lissajous figures (docs/turn_backs.json). Same start model, budget, seed "
        "and validation set as the loops stage.", UNIFORM_MIX_TEXT)
    lines += broad_mix()
    lines += distance_cap()
    lines += one_change("ablation_body_broad_cap", "capped", "generalist_state_body_broad_cap.yaml",
                        "Trained with the gate distance capped",
                        "`generalist_state_body_broad_cap.yaml` trains the broad mix in the body frame with "
                        "`env.gate_distance_cap: 10` from the start (above, the cap was applied to policies trained "
                        "without it).", CAP_TRAINED_TEXT)
    lines += one_change("ablation_body_broad_dives", "dives", "generalist_state_body_broad_dives.yaml",
                        "Split-S dives at every height",
                        "`generalist_state_body_broad_dives.yaml` trains the broad mix in the body frame with the split-S "
                        "pairs of the racing-element kinds placed up to 2 m lower (`tasks.generator_overrides`, "
                        "`stack_top_drop: [0.0, 2.0]`; docs/tracks.md): lower gates from 1 m up, as on SplitS, where "
                        "they were never below 2 m.", DIVES_TEXT)
    lines += one_change("ablation_body_broad_clearance", "clearance", "generalist_state_body_broad_clearance.yaml",
                        "Passing gates with room to spare",
                        "`generalist_state_body_broad_clearance.yaml` trains the broad mix in the body frame with the "
                        "frames 0.1 m nearer the drone (`env.sim.gate.clearance: 0.1`: its 0.15 m collision radius counts "
                        "as 0.25 m against frames in training; evaluation and validation fly the nominal world), after the "
                        "crash sites above.", CLEARANCE_TEXT)
    lines += crash_sites()
    lines += own_distribution()
    lines += plus_runs()
    lines += ["", "## How the policies fly SplitS", "",
              "Where the generalist's time goes on the track where its gap is largest: 8 jittered runs of 600 control "
              "steps each, the first 100 (the start) left out (`python scripts/flight_stats.py models/<model>/model.pt "
              "splits --runs 8 --json docs/flight_stats/splits_<model>.json`). The specialist flies at full thrust most "
              "of the time; the generalist of the paper's configuration never does, holds its thrust command at about "
              "half of full and flies 30 % slower on average (the interim generalist crashes on SplitS and restarts, so "
              "its figures mix several starts); the fine-tune gets most of the way back.", "", *flight_stats()]
    lines += ["", "## Fine-tuning the generalist on one track", "",
              "The generalist (`models/generalist_state_spline/`) trained on one core track with `--init-from` "
              "(`configs/experiments/ft_<track>.yaml`: the specialist's setup, learning rate 2·10^-4, 2·10^7 env-steps; "
              "the paper fine-tunes for 10^8). Fastest laps, 25 runs, seed 0 (success in brackets). The env-steps to reach "
              "the specialist are read from the training episodes of both runs "
              "(`python scripts/fine_tune_convergence.py --json docs/fine_tune_convergence.json`: success ≥ 95 % and a "
              "lap within 2 % of the specialist's final training lap; the paper: 23.19 % on average).", "",
              *fine_tuning(results)]
    lines += ["", "## The paper's ablations", "",
              "Each row is one config of `configs/experiments/`, trained for 5·10^7 env-steps per seed "
              "(`agileflight experiment run NAME total_env_steps=5e7 threads=1 validation.every=50 validation.runs=4 "
              "--seeds 0 1`) and evaluated on the checkpoint its validation set picked "
              "(`agileflight experiment eval NAME --seeds 0 1`: both test sets, 25 runs per track, seed 0). The paper's "
              "rows are at 5·10^8 env-steps with 96 environments; here 1024 slots, and half of the training episodes "
              "start before a random gate (`random_start_gate: 0.5`), which the paper does not describe. With 1024 slots "
              "the run that never switches still trains on 1024 different tracks, ten times the paper's 96: the "
              "switching rules have less to add here. Spearman's window is 100 iterations, not the paper's 600: a "
              "5·10^7 run has about 490. The specialist's row is the committed `models/st_splits/` (seed 0) beside "
              "`agileflight experiment run st_splits threads=1 --seeds 1` (its config's 6·10^7 env-steps, without "
              "validation: the final checkpoint); the forgetting run is `agileflight train "
              "configs/experiments/forgetting.yaml threads=1` (seed 0) beside `agileflight experiment run forgetting "
              "threads=1 --seeds 1`. A ± is half the range over seeds.", "", *ablations(), *ablation_figures(),
              *forgetting(), *validation_agreement()]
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
