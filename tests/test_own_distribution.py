"""scripts/own_distribution.py: fresh tracks of each kind a run trained on, with its overrides,
never a test track; each kind's figures are the ones of its tracks."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import own_distribution as od  # noqa: E402

MIX = {"tracks": [], "generator": "mix", "mix": {"spline": 0.5, "elements_loops": 0.5, "uniform": 0.0},
       "generator_overrides": {"elements_loops": {"stack_top_drop": [1.5, 2.0]}}, "testset_seed": 0}


def test_the_kinds_of_a_run_are_those_it_draws():
    assert od.kinds_of(MIX) == {"spline": 0.5, "elements_loops": 0.5}
    assert od.kinds_of({"generator": "elements"}) == {"elements": 1.0}
    with pytest.raises(ValueError, match="named tracks"):
        od.kinds_of({"tracks": ["splits"]})


def test_own_tracks_take_the_runs_overrides_and_seeds():
    tracks = od.own_tracks(MIX, 2, 700_000)
    assert set(tracks) == {"spline", "elements_loops"}
    assert [t.name for t in tracks["spline"]] == ["spline-700000", "spline-700001"]
    plain = od.own_tracks({**MIX, "generator_overrides": {}}, 2, 700_000)
    # the override lowers the split-S pairs of the tracks that have one; the spline tracks do not change
    same = lambda a, b: np.shape(a.positions) == np.shape(b.positions) and np.allclose(a.positions, b.positions)  # noqa: E731
    assert all(same(a, b) for a, b in zip(tracks["spline"], plain["spline"]))
    assert not all(same(a, b) for a, b in zip(tracks["elements_loops"], plain["elements_loops"]))


def test_the_script_writes_each_kinds_figures(tmp_path):
    out = tmp_path / "own.json"
    ckpt = ROOT / "models" / "generalist_state_body_broad" / "model.pt"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "own_distribution.py"), str(ckpt), "--count", "2",
                    "--runs", "2", "--steps", "60", "--json", str(out), "--save-tracks", str(tmp_path / "tracks")],
                   check=True, timeout=300, cwd=ROOT)
    r = json.loads(out.read_text())
    # the saved tracks are the ones flown, and load back as they were drawn
    from agileflight.rl.checkpoint import load_checkpoint
    from agileflight.tracks.io import load_track

    saved = {p.stem: load_track(p) for p in (tmp_path / "tracks").glob("*.yaml")}
    assert sorted(saved) == sorted(t["name"] for t in r["tracks"])
    drawn = od.own_tracks(load_checkpoint(ckpt)["config"]["tasks"], 2, 700_000)
    for t in (t for ts in drawn.values() for t in ts):
        assert np.allclose(saved[t.name].positions, t.positions)
    assert set(r["kinds"]) == set(r["mix"]) == {"spline", "spline_wide", "elements", "elements_wide", "elements_loops"}
    assert len(r["tracks"]) == 10 and all(t["runs"] == 2 for t in r["tracks"])
    for kind, k in r["kinds"].items():
        mine = [t for t in r["tracks"] if t["name"].startswith(f"{kind}-")]
        assert len(mine) == 2 and k["tracks_flown"] == sum(t["success_rate"] > 0 for t in mine)
