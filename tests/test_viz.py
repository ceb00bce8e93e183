"""Flight replays and training-curve pictures."""
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image

from agileflight.eval.evaluate import load_policy
from agileflight.tracks.library import resolve_tracks
from agileflight.viz.flight import fly, gate_status
from agileflight.viz.replay import drone_segments, frame_steps, render_frames, write_animation

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def flight():
    torch.set_num_threads(1)
    return fly(load_policy(str(ROOT / "models" / "st_splits" / "model.pt")), resolve_tracks(["splits"])[0],
               max_steps=60, laps=1)


def test_frame_steps():
    assert frame_steps(10, 3) == [0, 3, 6, 9, 10]
    assert frame_steps(9, 3) == [0, 3, 6, 9]
    assert frame_steps(0, 2) == [0]
    with pytest.raises(ValueError):
        frame_steps(5, 0)


def test_flight_record_and_gate_colours(flight):
    assert flight.steps == 60 and not flight.crash  # 1.2 s: well before the lap ends
    assert flight.pos.shape == (61, 3) and flight.quat.shape == (61, 4)
    np.testing.assert_allclose(flight.pos[0], flight.track.start_position, atol=1e-5)  # no jitter
    passed = np.nonzero(flight.passed >= 0)[0]
    assert passed.size >= 1 and flight.passed[passed[0]] == 0  # SplitS starts through gate 0
    status = gate_status(flight)
    k = passed[0]
    assert status[k - 1, 0] == 1 and status[k, 0] == 2 and status[k, 1] == 1  # next -> passed; gate 1 next
    assert (status[0] == np.array([1, 0, 0, 0, 0, 0, 0])).all()


def test_attitude_glyph_follows_the_quaternion(flight):
    seg = drone_segments(flight, 1.0)
    assert seg.shape == (61, 5, 2, 3)
    # at the start the drone is level and faces start_yaw: the thrust axis points up
    np.testing.assert_allclose(seg[0, 4, 1] - seg[0, 4, 0], [0, 0, 1], atol=1e-5)
    front = (seg[0, 0, 1] + seg[0, 1, 1]) / 2 - seg[0, 0, 0]
    yaw = flight.track.start_yaw
    np.testing.assert_allclose(front[:2] / np.linalg.norm(front[:2]), [np.cos(yaw), np.sin(yaw)], atol=1e-5)


def test_replay_writes_a_gif_with_one_frame_per_stride(flight, tmp_path):
    out = write_animation(render_frames(flight, stride=4, dpi=40), tmp_path / "f.gif", fps=12.5)
    with Image.open(out) as im:
        assert im.format == "GIF" and im.n_frames == len(frame_steps(60, 4)) == 16
        assert im.info["duration"] == 80


def test_replay_command(tmp_path):
    from agileflight.cli import main

    out = tmp_path / "r.gif"
    assert main(["replay", "--checkpoint", str(ROOT / "models" / "st_splits" / "model.pt"), "--track", "splits",
                 "--out", str(out), "--max-steps", "25", "--stride", "5", "--dpi", "40", "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 6


def test_unknown_animation_format(flight, tmp_path):
    with pytest.raises(ValueError, match="gif"):
        write_animation(render_frames(flight, stride=30, dpi=30), tmp_path / "f.avi", fps=10)


def test_plot_command_writes_a_png(tmp_path):
    from agileflight.cli import main

    run = tmp_path / "runs" / "tiny"
    run.mkdir(parents=True)
    rows = [{"env_steps": 1000 * i, "ep_return": float(i), "ep_gates": i / 2, "success_rate": None,
             "lap_time_best": float("nan"), "action_std": 0.5 - 0.01 * i, "switches": i} for i in range(1, 6)]
    (run / "metrics.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows) + '{"env_steps": 6000, "ep_')
    assert main(["plot", "tiny", "--runs-dir", str(tmp_path / "runs")]) == 0  # a partial last line is a run in progress
    with Image.open(run / "training.png") as im:
        assert im.format == "PNG" and im.size[0] > 600
    out = tmp_path / "elsewhere.png"
    assert main(["plot", str(run / "metrics.jsonl"), "--out", str(out)]) == 0 and out.is_file()
    assert main(["plot", "missing-run", "--runs-dir", str(tmp_path / "runs")]) == 2


def test_replay_mp4_when_ffmpeg_is_there(flight, tmp_path):
    from agileflight.viz.replay import ffmpeg_path

    if ffmpeg_path() is None:
        pytest.skip("ffmpeg not found by matplotlib: MP4 replays are unavailable, GIFs are not")
    out = write_animation(render_frames(flight, stride=10, dpi=40), tmp_path / "f.mp4", fps=5)
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container


def test_a_crash_ends_the_flight_where_it_happened():
    # the SplitS specialist leaves the figure-8 arena within a second
    f = fly(load_policy(str(ROOT / "models" / "st_splits" / "model.pt")), resolve_tracks(["figure8"])[0],
            max_steps=200, laps=1)
    assert f.crash in ("gate", "ground", "bounds") and f.steps < 200
    # the last recorded position is the drone's before the crash, not the start the env reset it to
    assert np.linalg.norm(f.pos[-1] - f.track.start_position) > 1.0


def test_plot_adds_validation_panels_and_the_source_of_an_init_from_run(tmp_path, monkeypatch):
    from agileflight.viz import curves

    rows = [{"iteration": 0, "env_steps": 0, "init_from": "src.pt", "init_from_env_steps": 5_000_000}]
    rows += [{"env_steps": 1000 * i, "ep_return": float(i), "ep_gates": 1.0, "success_rate": 0.5,
              "lap_time_best": 3.0, "action_std": 0.1, "switches": i} for i in range(1, 4)]
    rows += [{"env_steps": 2000, "val_in_s_pw": 0.2, "val_oof_s_pw": 0.1, "val_in_success": 0.9, "val_oof_success": 0.5}]
    drawn = []
    import matplotlib.axes

    orig = matplotlib.axes.Axes.plot

    def spy(self, x, y, *a, **k):
        drawn.append((self.get_title(), list(x), list(y), k.get("label")))
        return orig(self, x, y, *a, **k)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", spy)
    out = curves.plot_training(rows, tmp_path / "t.png")
    assert out.is_file()
    # three training points at 5.001..5.003 M (the source's env-steps added), the init record not drawn
    assert drawn[0][1] == [5.001, 5.002, 5.003] and drawn[0][2] == [1.0, 2.0, 3.0]
    labels = [d[3] for d in drawn if d[3]]
    assert labels == ["in-family", "out-of-family", "in-family", "out-of-family"]
    val = [d for d in drawn if d[3]]
    assert val[0][1] == [5.002] and val[0][2] == [0.2] and val[1][2] == [0.1] and val[3][2] == [0.5]


def test_plot_of_a_distillation_draws_its_imitation_and_the_students_share(tmp_path, monkeypatch):
    from agileflight.viz import curves

    rows = [{"env_steps": 12800 * i, "imitation_loss_before": 0.1 / i, "ep_gates": float(i), "success_rate": 0.0,
             "student_share": 1 - 0.8 ** i, "lr": 3e-4, "switches": 0, "beta": 0.8 ** i} for i in range(1, 4)]
    rows += [{"env_steps": 25600, "val_in_s_pw": 0.1, "val_oof_s_pw": 0.05, "val_in_success": 0.4, "val_oof_success": 0.2}]
    lines = []
    import matplotlib.axes

    orig = matplotlib.axes.Axes.plot

    def spy(self, x, y, *a, **k):
        lines.append((self, list(y)))
        return orig(self, x, y, *a, **k)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", spy)
    assert curves.plot_training(rows, tmp_path / "d.png").is_file()
    drawn = {}
    for ax, y in lines:  # titles are set after the lines: read them once drawn
        drawn.setdefault(ax.get_title(), y)
    assert drawn["imitation loss on new states"] == pytest.approx([0.1, 0.05, 0.1 / 3])
    assert drawn["share flown by the student"] == pytest.approx([0.2, 0.36, 0.488])
    assert drawn["validation S_pw"] == [0.1]
    assert "episode return" not in drawn
