"""The test set (disjoint from training), batching for the simulator, and the commands."""
from __future__ import annotations

import json

import numpy as np
import pytest

from agileflight.cli import main
from agileflight.tracks.generate import make_generator
from agileflight.tracks.io import load_track
from agileflight.tracks.library import library_names, load_library_track
from agileflight.tracks.testset import TOLERANCE, TestSet, build_testset, load_testset, track_distance


@pytest.fixture(scope="module")
def testset():
    return TestSet(build_testset(0), seed=0)


def test_testset_is_nine_human_and_31_spline_tracks(testset):
    names = testset.names
    assert len(testset) == 40 and names[:9] == library_names()
    spline = testset.tracks[9:]
    assert all(t.name.startswith("test-spline-") and t.spline is not None for t in spline)
    assert all(6 <= t.num_gates <= 8 for t in testset)
    assert {t.num_gates for t in spline} == {6, 7, 8}
    assert all(t.meta["stream"] == "test" for t in spline)
    assert build_testset(0)[20].positions.tolist() == testset.tracks[20].positions.tolist()
    assert build_testset(1)[20].positions.tolist() != testset.tracks[20].positions.tolist()


def test_testset_tracks_are_mutually_distinct(testset):
    ts = testset.tracks
    for i in range(len(ts)):
        for j in range(i + 1, len(ts)):
            assert track_distance(ts[i], ts[j]) > TOLERANCE, (ts[i].name, ts[j].name)


def test_training_tracks_are_not_in_the_testset(testset):
    gen = make_generator("spline")
    for seed in range(150):
        assert not testset.contains(gen(seed)), seed
    for t in testset:
        assert testset.contains(t)


def test_contains_sees_shifted_reversed_and_jittered_copies(testset):
    t = load_library_track("figure8")
    copy = load_library_track("figure8")
    order = np.roll(np.arange(t.num_gates)[::-1], 3)
    copy.positions = t.positions[order] + np.random.default_rng(0).uniform(-0.2, 0.2, t.positions.shape)
    assert track_distance(t, copy) < 0.4 and testset.contains(copy)
    copy.positions[2] += [2.0, 0, 0]
    assert not testset.contains(copy)


def test_generator_excludes_test_tracks():
    plain = make_generator("spline")
    banned = TestSet([plain(7)])
    guarded = make_generator("spline", exclude=banned)
    t = guarded(7)
    assert t.meta.get("retry") == 1 and not banned.contains(t)
    assert guarded(8).positions.tolist() == plain(8).positions.tolist()


def test_write_and_load_testset(tmp_path, testset):
    out = tmp_path / "testset"
    assert main(["tracks", "testset", "--seed", "0", "--out", str(out)]) == 0
    loaded = load_testset(out)
    assert loaded.names == testset.names and loaded.seed == 0
    assert loaded.tracks[30].positions.tolist() == testset.tracks[30].positions.tolist()
    assert main(["tracks", "check", str(out), "-q"]) == 0


def test_stack_tracks_pads_with_the_last_gate():
    torch = pytest.importorskip("torch")
    pytest.importorskip("agileflight.sim.gates")
    from agileflight.tracks.batch import stack_tracks

    tracks = [load_library_track("oval"), load_library_track("splits"), load_library_track("bigs")]
    g = stack_tracks(tracks)
    assert g.centers.shape == (3, 8, 3) and g.centers.dtype == torch.float32
    assert g.count.tolist() == [6, 7, 8] and g.mask.dtype == torch.bool
    assert g.mask.sum(1).tolist() == [6, 7, 8]
    np.testing.assert_allclose(g.centers[0, 6:].numpy(), np.repeat(tracks[0].positions[-1:], 2, 0), rtol=1e-6)
    np.testing.assert_allclose(g.yaws[1, :7].numpy(), tracks[1].yaws, rtol=1e-6)
    assert g.half_size.tolist() == [0.75] * 3
    np.testing.assert_allclose(g.bounds[1].numpy(), tracks[1].bounds, rtol=1e-6)
    assert stack_tracks(tracks[:1], max_gates=10).centers.shape == (1, 10, 3)
    with pytest.raises(ValueError, match="bigs"):
        stack_tracks(tracks, max_gates=7)


def test_commands(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(["tracks", "generate", "--count", "3", "--seed", "4", "--out", str(out)]) == 0
    files = sorted(out.glob("*.yaml"))
    assert [f.name for f in files] == ["spline-000004.yaml", "spline-000005.yaml", "spline-000006.yaml"]
    assert load_track(files[1]).positions.tolist() == make_generator("spline")(5).positions.tolist()
    assert main(["tracks", "generate", "--generator", "uniform", "--count", "2", "--out", str(tmp_path / "u")]) == 0
    assert main(["tracks", "check", *map(str, files), "splits"]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: b\ngate_size: 1.5\nbounds: [-10, -8, 0, 14, 9, 6]\n"
                   "gates: [{position: [0, 0, 2], yaw_deg: 0}, {position: [0.5, 0, 2], yaw_deg: 0}]\n")
    capsys.readouterr()
    assert main(["tracks", "check", str(bad), "splits"]) == 1
    text = capsys.readouterr().out
    assert "gate spacing" in text and "0.50 m apart" in text and "1 of 2 tracks pass" in text
    bad.write_text("name: b\ngate_size: big\n")
    assert main(["tracks", "check", str(bad)]) == 1
    assert "gate_size" in capsys.readouterr().out
    assert main(["tracks", "show", "splits"]) == 0
    assert "-130.0" in capsys.readouterr().out
    png = tmp_path / "p.png"
    assert main(["tracks", "plot", str(files[0]), "splits", "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_bench_tracks_json(capsys):
    assert main(["bench", "tracks", "--count", "5", "--repeats", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    kinds = {r["generator"]: r for r in rows}
    assert set(kinds) == {"spline", "uniform"}
    assert kinds["spline"]["tracks_per_s"] > 0 and 0 < kinds["spline"]["acceptance_rate"] <= 1
