"""The figures quoted in README.md and docs/results.md are the ones in the committed
evaluation JSONs (models/<model>/eval_<set>.json, models/st_splits/lap_time_bound.json), to
the digits quoted: a re-run evaluation whose JSON changed and whose docs did not fails here.
The tables are parsed; nothing is regenerated, so a wrong generator is caught too.
"""
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models"


def evals() -> dict[tuple[str, str], dict]:
    return {(p.parent.name, p.stem.removeprefix("eval_")): json.loads(p.read_text())
            for p in sorted(MODELS.glob("*/eval_*.json"))}


def load_script(name: str):
    """scripts/<name>.py as a module (the scripts are not a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def tables(text: str) -> list[list[dict]]:
    """Every markdown table of `text` as a list of {header: cell} rows."""
    out, lines = [], text.splitlines()
    for i in range(len(lines) - 1):
        if lines[i].startswith("|") and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", lines[i + 1].strip()):
            head = [c.strip() for c in lines[i].strip().strip("|").split("|")]
            rows = []
            for line in lines[i + 2:]:
                if not line.startswith("|"):
                    break
                rows.append(dict(zip(head, (c.strip() for c in line.strip().strip("|").split("|")))))
            out.append(rows)
    return out


def table_with(text: str, *columns: str) -> list[dict]:
    found = [t for t in tables(text) if t and all(c in t[0] for c in columns)]
    assert len(found) == 1, f"expected one table with columns {columns}, found {len(found)}"
    return found[0]


def pct(x: float, decimals: int) -> str:
    return f"{100 * x:.{decimals}f}"


def splits_result(model: str) -> dict:
    """A model's SplitS figures: its own SplitS evaluation if it has one, else SplitS in its test set run."""
    e = evals()
    r = e.get((model, "splits")) or e[(model, "testset")]
    (t,) = [t for t in r["tracks"] if t["name"] == "splits"]
    return t


# ---------------------------------------------------------------------------------- README
def readme_rows() -> list[dict]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Results", 1)[1].split("\n## ", 1)[0]
    (t,) = [t for t in tables(section)]
    return t


def test_readme_results_table_matches_the_jsons():
    rows = readme_rows()
    testset_col = next(c for c in rows[0] if "unseen tracks" in c)
    oof_col = next(c for c in rows[0] if "out-of-family tracks" in c)
    m = re.fullmatch(r"(\d+) unseen tracks \((\d+) runs each, seed (\d+)\)", testset_col)
    assert m, testset_col
    n_tracks, runs, seed = map(int, m.groups())
    checked = 0
    for row in rows:
        first = row["policy"]
        mm = re.search(r"`models/([^/`]+)/`", first)
        if not mm:
            continue
        model = mm.group(1)
        r = evals()[(model, "testset")]
        assert (len(r["tracks"]), r["runs"], r["seed"]) == (n_tracks, runs, seed), model
        q = re.fullmatch(r"S_pw ([0-9.]+), success ([0-9.]+) %", row[testset_col])
        assert q, row[testset_col]
        assert q.group(1) == f"{r['s_pw']:.{len(q.group(1).split('.')[1])}f}", (model, "S_pw", q.group(1), r["s_pw"])
        assert q.group(2) == pct(r["success_rate"], len(q.group(2).split(".")[1])), (model, "success", q.group(2))
        o, q = evals()[(model, "testset_oof")], re.fullmatch(r"S_pw ([0-9.]+), success ([0-9.]+) %", row[oof_col])
        assert q, row[oof_col]
        assert q.group(1) == f"{o['s_pw']:.{len(q.group(1).split('.')[1])}f}", (model, "out-of-family S_pw")
        assert q.group(2) == pct(o["success_rate"], len(q.group(2).split(".")[1])), (model, "out-of-family success")
        steps = re.search(r"(\d(?:\.\d+)?e\d+) env-steps", first)
        assert steps and abs(r["env_steps"] / float(steps.group(1)) - 1) < 0.05, (model, steps, r["env_steps"])
        s = re.fullmatch(r"([0-9.]+) %(?:, ([0-9.]+) s)?", row["SplitS"])  # no lap quoted: none flown
        assert s, row["SplitS"]
        t = splits_result(model)
        assert s.group(1) == pct(t["success_rate"], 0), (model, "SplitS success", s.group(1))
        if s.group(2) is None:
            assert t["fastest_lap_s"] is None, (model, "SplitS has a lap the README leaves out")
        else:
            assert s.group(2) == f"{t['fastest_lap_s']:.{len(s.group(2).split('.')[1])}f}", (model, "SplitS lap")
        checked += 1
    assert checked >= 2  # the generalist and the single-track policy


def test_readme_lap_time_bound_matches_its_json():
    (row,) = [r for r in readme_rows() if "lower bound" in r["SplitS"]]
    q = re.fullmatch(r"([0-9.]+) s \(lower bound\)", row["SplitS"])
    bound = json.loads((MODELS / "st_splits" / "lap_time_bound.json").read_text())
    (t,) = [t for t in bound["tracks"] if t["track"] == "splits"]
    assert q.group(1) == f"{t['lap_s']:.{len(q.group(1).split('.')[1])}f}"


# ------------------------------------------------------------------------- docs/results.md
@pytest.fixture(scope="module")
def results_md() -> str:
    return (ROOT / "docs" / "results.md").read_text()


def test_every_evaluation_table(results_md):
    rows = table_with(results_md, "model", "track set", "S_pw", "success", "tracks flown")
    e = evals()
    assert {(r["model"], r["track set"]) for r in rows} == set(e), "every committed evaluation is listed, and only those"
    for row in rows:
        r = e[(row["model"], row["track set"])]
        assert row["tracks"] == str(len(r["tracks"]))
        assert row["runs/track"] == str(r["runs"]) and row["seed"] == str(r["seed"])
        assert row["S_pw"] == f"{r['s_pw']:.4f}", row
        assert row["success"] == f"{pct(r['success_rate'], 1)}%", row
        assert row["tracks flown"] == str(r["tracks_flown"]) == str(sum(t["success_rate"] > 0 for t in r["tracks"]))
        assert float(row["env-steps"]) == float(f"{r['env_steps']:.3g}"), row


def test_side_by_side_table(results_md):
    rows = table_with(results_md, "model", "in-family S_pw", "out-of-family S_pw")
    e = evals()
    assert {r["model"] for r in rows} == {m for m, s in e if s in ("testset", "testset_oof")}
    for row in rows:
        for prefix, tset in (("in-family", "testset"), ("out-of-family", "testset_oof")):
            r = e.get((row["model"], tset))
            if r is None:
                assert row[f"{prefix} S_pw"] == row[f"{prefix} success"] == "-"
                continue
            assert row[f"{prefix} S_pw"] == f"{r['s_pw']:.4f}", (row, prefix)
            assert row[f"{prefix} success"] == f"{pct(r['success_rate'], 1)}%", (row, prefix)


def test_out_of_family_success_by_kind(results_md):
    rows = table_with(results_md, "model", "published", "fourier")
    e = evals()
    for row in rows:
        r = e[(row["model"], "testset_oof")]
        for kind, cell in row.items():
            if kind == "model":
                continue
            mine = [t for t in r["tracks"]
                    if (t["name"].split("-")[1] if t["name"].startswith("oof-") else "published") == kind]
            assert mine, kind
            ok = sum(t["success_rate"] * t["runs"] for t in mine) / sum(t["runs"] for t in mine)
            assert cell == f"{pct(ok, 0)}% ({len(mine)})", (row["model"], kind, cell)
        assert sum(int(re.search(r"\((\d+)\)", c).group(1)) for k, c in row.items() if k != "model") == len(r["tracks"])


def test_core_tracks_table(results_md):
    rows = table_with(results_md, "model", "track set", "track", "fastest lap [s]")
    e = evals()
    assert rows
    lap = lambda x: "-" if x is None else f"{x:.3f}"  # noqa: E731
    for row in rows:
        (t,) = [t for t in e[(row["model"], row["track set"])]["tracks"] if t["name"] == row["track"]]
        assert row["success"] == f"{pct(t['success_rate'], 0)}%", row
        assert row["fastest lap [s]"] == lap(t["fastest_lap_s"]), row
        assert row["mean lap [s]"] == lap(t["mean_lap_s"]), row
        assert row["± std"] == lap(t["std_lap_s"]), row


def test_the_jsons_agree_with_themselves():
    """S_pw and success in each JSON follow from its own per-track rows (the figures above
    are only as good as these)."""
    for (model, tset), r in evals().items():
        tr = r["tracks"]
        assert r["s_pw"] == pytest.approx(sum(t["success_rate"] * t["score"] for t in tr) / len(tr), abs=1e-9), (model, tset)
        runs = sum(t["runs"] for t in tr)
        assert r["success_rate"] == pytest.approx(sum(t["success_rate"] * t["runs"] for t in tr) / runs, abs=1e-9)
        assert all(t["runs"] == r["runs"] for t in tr)
        for t in tr:
            if t["success_rate"] > 0:
                assert 1 / t["fastest_lap_s"] >= t["score"] - 1e-9  # the fastest lap bounds the mean of 1/lap


def test_generalist_against_specialists_tables(results_md):
    """Table 1 for the generalist, then for the paper-configuration and body-frame ones: every lap and
    gap from the JSONs, a track the generalist does not fly shown without a gap and left out of the mean."""
    found = [t for t in tables(results_md)
             if t and all(c in t[0] for c in ("track", "specialist fastest [s]", "gap: 1 − specialist/generalist"))]
    e = evals()
    models = [m for m in ("generalist_state", "generalist_state_spline", "generalist_state_body_broad")
              if (m, "testset") in e]
    assert len(found) == len(models) >= 1
    for rows, model in zip(found, models):
        gen = {t["name"]: t for t in e[(model, "testset")]["tracks"]}
        per_track = [r for r in rows if not r["track"].startswith("mean")]
        assert {r["track"] for r in per_track} == {m.removeprefix("st_") for m, s in e if s == m.removeprefix("st_")}
        gaps = []
        for row in per_track:
            (st,) = e[(f"st_{row['track']}", row["track"])]["tracks"]
            g = gen[row["track"]]
            assert row["specialist fastest [s]"] == f"{st['fastest_lap_s']:.3f}"
            if g["fastest_lap_s"] is None:
                assert row["generalist fastest [s]"] == row["gap: 1 − specialist/generalist"] == "-", (model, row)
                continue
            assert row["generalist fastest [s]"] == f"{g['fastest_lap_s']:.3f}"
            gap = 1 - st["fastest_lap_s"] / g["fastest_lap_s"]
            assert row["gap: 1 − specialist/generalist"] == f"{pct(gap, 1)}%"
            gaps.append(gap)
        (mean,) = [r for r in rows if r["track"].startswith("mean")]
        assert mean["track"] == f"mean of {len(gaps)}", model
        assert mean["gap: 1 − specialist/generalist"] == f"{pct(sum(gaps) / len(gaps), 1)}%"


def test_ablation_curves_extract_the_validation_records_and_draw_both_figures(tmp_path):
    """scripts/ablation_curves.py on two hand-made runs: only validation records are taken,
    per track for the forgetting run, with its sequence from the run's config."""
    mod = load_script("ablation_curves")
    runs = tmp_path / "runs"
    for name, val, cfg in (
            ("generalist_state_paper_s0", {"val_in_s_pw": 0.2, "val_oof_s_pw": 0.05, "val_score": 0.125}, ""),
            ("forgetting", {"val_track_figure8_success": 1.0, "val_track_bigs_success": 0.0, "val_in_s_pw": 0.1,
                            "val_score": 0.1}, "tasks: {sequence: [figure8, bigs], sequence_steps: 1000}\n"),
            ("forgetting_s1", {"val_track_figure8_success": 0.5, "val_track_bigs_success": 1.0, "val_score": 0.2},
             "tasks: {sequence: [figure8, bigs], sequence_steps: 1000}\n"),
            ("unrelated_s0", {"val_in_s_pw": 0.9, "val_score": 0.9}, "")):
        d = runs / name
        d.mkdir(parents=True)
        (d / "config.yaml").write_text(cfg)
        lines = [{"env_steps": 100, "ep_return": 1.0}, {"env_steps": 200, **val}, {"env_steps": 300, "ep_return": 2.0},
                 {"env_steps": 400, **{k: v / 2 for k, v in val.items()}}]
        (d / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in lines))
    curves = tmp_path / "curves"
    wrote = sorted(p.name for p in mod.refresh(runs, curves))
    assert wrote == ["forgetting.json", "forgetting_s1.json", "generalist_state_paper_s0.json"]
    paper = json.loads((curves / "generalist_state_paper_s0.json").read_text())
    assert paper["env_steps"] == [200, 400] and paper["val_in_s_pw"] == [0.2, 0.1] and paper["sequence"] == []
    f = json.loads((curves / "forgetting.json").read_text())
    assert f["sequence"] == ["figure8", "bigs"] and f["val_track_bigs_success"] == [0.0, 0.0]
    # the run trained from its config is seed 0, experiment runs carry theirs
    seeds = mod.forgetting_seeds(curves)
    assert [k for k, _ in seeds] == [0, 1] and seeds[1][1]["val_track_figure8_success"] == [0.5, 0.25]
    for plot, name in ((lambda out, c: mod.plot_rows(mod.SWITCHING, "switching", out, c), "s.png"),
                       (mod.plot_forgetting, "f.png")):
        out = plot(tmp_path / name, curves)
        assert out.stat().st_size > 10_000 and out.read_bytes()[:4] == b"\x89PNG"


def _s_pw_of_both(path: Path) -> tuple[float, float]:
    """A checkpoint's in-family and out-of-family S_pw from its JSON(s), read here, not by the generator."""
    r = json.loads(path.read_text())
    if "sets" in r:
        return r["sets"][0]["s_pw"], r["sets"][1]["s_pw"]
    return r["s_pw"], json.loads(path.with_name(f"{path.stem}_oof.json").read_text())["s_pw"]


def test_validation_agreement_table(results_md):
    """Every run with a validation pick and a final checkpoint on both test sets is a row (a run
    without validation, whose pick is its final checkpoint, is not), and its 'pick better'
    verdicts follow from the two JSONs; the count in the text below is theirs."""
    rows = table_with(results_md, "run", "pick at [M env-steps]", "pick better: in-family, out-of-family, mean")
    abl = ROOT / "docs" / "ablations"
    expected = {f"`{p.stem}`": (p, abl / f"{p.stem}_final.json") for p in abl.glob("*_s[0-9]*.json")
                if not p.stem.endswith("_final") and (abl / f"{p.stem}_final.json").is_file()
                and json.loads(p.read_text())["checkpoint"].endswith("best_val.pt")}
    for d in (ROOT / "docs").glob("ablation_*"):
        if (d / "eval_best_val_testset.json").is_file() and (d / "eval_final_testset.json").is_file():
            expected[f"`docs/{d.name}/`"] = (d / "eval_best_val_testset.json", d / "eval_final_testset.json")
    assert {r["run"] for r in rows} == set(expected)
    wins = [0, 0, 0]
    for row in rows:
        (pi, po), (fi, fo) = (_s_pw_of_both(p) for p in expected[row["run"]])
        verdict = [pi > fi, po > fo, pi + po > fi + fo]
        assert row["pick better: in-family, out-of-family, mean"] == ", ".join("yes" if v else "no" for v in verdict)
        assert row["pick: in-family / out-of-family S_pw"] == f"{pi:.4f} / {po:.4f}"
        wins = [w + v for w, v in zip(wins, verdict)]
    assert (f"Over {len(rows)} runs the validation pick is the better of the two on the in-family set in {wins[0]}, "
            f"on the out-of-family set in {wins[1]}, on the mean of both in {wins[2]}.") in results_md


def test_the_ablation_summary_counts_the_verdicts_of_the_claims_table(results_md):
    """The sentence under the paper's directions counts that table's verdicts, in family and out of
    family; each verdict follows from the two rows' S_pw in the ablation table (mean and half-range)."""
    rows = table_with(results_md, "the paper's direction", "holds", "holds out of family")
    spread = "within the seeds' spread"
    verb = lambda k, one, many: f"{k} {one if k == 1 else many}"  # noqa: E731

    def tally(verdicts):
        held, rev, within = (verdicts.count(v) for v in ("yes", "no", spread))
        pending = len(verdicts) - held - rev - within
        return (f"{verb(held, 'holds', 'hold')}, {verb(rev, 'is', 'are')} reversed beyond the seeds' spread, "
                f"{verb(within, 'is', 'are')} within it"
                + (f", {verb(pending, 'waits', 'wait')} for a run or a second seed" if pending else ""))

    assert (f"Of the paper's {len(rows)} directions, in family {tally([r['holds'] for r in rows])}; out of family "
            f"{tally([r['holds out of family'] for r in rows])} (") in results_md
    ablation = table_with(results_md, "row", "experiment", "seeds", "paper")

    def mean_half(cell: str) -> tuple[float, float]:
        m, _, h = cell.partition(" ± ")
        return float(m), float(h or 0)

    for row in rows:
        for here, holds, column in (("here (in-family S_pw, mean over seeds)", "holds", "in-family S_pw"),
                                    ("out-of-family S_pw", "holds out of family", "out-of-family S_pw")):
            if row[holds] not in ("yes", "no", spread):
                continue
            a, b = row[here].split(" (")[0].split(" against ")
            (ra,) = [r for r in ablation if mean_half(r[column])[0] == float(a)]
            (rb,) = [r for r in ablation if mean_half(r[column])[0] == float(b)]
            assert int(ra["seeds"]) >= 2 and int(rb["seeds"]) >= 2, row
            half = max(mean_half(ra[column])[1], mean_half(rb[column])[1])
            # the table's figures are rounded to 4 decimals: leave that much slack at the border
            if abs(abs(float(a) - float(b)) - half) > 2e-4:
                assert (row[holds] == spread) == (abs(float(a) - float(b)) < half), (row, holds)


def test_own_distribution_table(results_md):
    """Each checkpoint's success per kind, overall and S_pw are its JSON's (docs/own_distribution/)."""
    rows = table_with(results_md, "checkpoint", "env-steps", "elements_loops", "all", "S_pw")
    d = ROOT / "docs" / "own_distribution"
    results = {p.stem: json.loads(p.read_text()) for p in d.glob("*.json")}
    assert len(rows) == len(results)
    by_steps = {}
    for r in results.values():
        by_steps.setdefault(f"{r['env_steps']:.3g}", []).append(r)
    for row in rows:
        candidates = [r for r in by_steps[row["env-steps"]] if f"{r['s_pw']:.4f}" == row["S_pw"]]
        assert len(candidates) == 1, row
        (r,) = candidates
        assert row["all"] == f"{pct(r['success_rate'], 1)}%"
        for kind, k in r["kinds"].items():
            assert row[kind] == f"{pct(k['success_rate'], 0)}%", (row["checkpoint"], kind)


def test_forgetting_fates_and_verdict():
    """A track a seed never learned is no evidence; one it learned is lost when the run's last three
    validations average below one half."""
    mod = load_script("results_table")
    assert mod.forgetting_fate([0.0, 0.5, 0.5]) == "never learned"
    assert mod.forgetting_fate([1.0, 0.25, 0.0, None, 0.5]) == "lost"      # (0.25 + 0.0 + 0.5) / 3
    assert mod.forgetting_fate([0.0, 0.75, 0.5, 0.5, 0.5]) == "kept"
    every = mod.forgetting_verdict([("a", ["lost", "lost"]), ("b", ["lost", "never learned"])], [0, 1])
    assert every.startswith("The paper's claim") and " holds here: of the 3 times" in every and "lost 3 times" in every
    assert "a lost in every seed; b lost in seed 0, never learned in seed 1" in every
    part = mod.forgetting_verdict([("a", ["lost", "kept"])], [0, 1])
    assert "holds in part" in part and "lost 1 time:" in part
    assert "does not hold" in mod.forgetting_verdict([("a", ["kept"])], [0])
    assert "cannot be checked" in mod.forgetting_verdict([("a", ["never learned"])], [0])


def test_the_forgetting_verdict_in_the_report_is_the_curves(results_md):
    """The sentence in docs/results.md is what the committed curves give."""
    mod = load_script("results_table")
    sentence = next(line for line in mod.forgetting() if line.startswith("The paper's claim"))
    assert sentence in results_md
