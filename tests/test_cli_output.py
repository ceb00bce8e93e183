"""What the CLI prints: user errors as one `error: ...` line and exit status 2, never a traceback;
progress bars that never mix into `--json -` output."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "agileflight.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def _one_error_line(out: subprocess.CompletedProcess) -> str:
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr
    return lines[0]


def test_missing_checkpoint(tmp_path):
    line = _one_error_line(_cli("eval", "--checkpoint", str(tmp_path / "missing.pt"), "--tracks", "splits"))
    assert "missing.pt" in line


def test_missing_track_file(tmp_path):
    line = _one_error_line(_cli("eval", "--checkpoint", "models/st_splits/model.pt",
                                "--tracks", str(tmp_path / "nowhere.yaml")))
    assert "nowhere.yaml" in line


def test_track_errors_are_user_errors(monkeypatch, capsys):
    """A track that cannot be generated (the tracks package's own error type) is reported, not raised."""
    import agileflight.commands.eval as eval_command
    from agileflight.cli import main, user_errors
    from agileflight.tracks.errors import TrackGenerationError

    assert TrackGenerationError in user_errors()

    def fail(args):
        raise TrackGenerationError("spline generator: no valid track in 10 attempts;\nconstraint 'gate_spacing'")

    monkeypatch.setattr(eval_command, "_eval", fail)
    assert main(["eval", "--checkpoint", "x.pt", "--tracks", "splits"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: spline generator: no valid track in 10 attempts; constraint 'gate_spacing'"]


def test_a_bug_still_shows_its_traceback(monkeypatch):
    import agileflight.commands.eval as eval_command
    from agileflight.cli import main

    def bug(args):
        raise KeyError("not a user error")

    monkeypatch.setattr(eval_command, "_eval", bug)
    with pytest.raises(KeyError):
        main(["eval", "--checkpoint", "x.pt", "--tracks", "splits"])


def test_eval_json_on_stdout_stays_clean(capsys):
    from agileflight.cli import main

    assert main(["eval", "--checkpoint", str(ROOT / "models" / "st_splits" / "model.pt"), "--tracks", "splits",
                 "--runs", "2", "--steps", "20", "--json", "-"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["runs"] == 2  # stdout is the JSON document and nothing else
    assert "S_pw" in out.err  # the table went to stderr


def test_progress_is_off_when_quiet_or_not_a_terminal():
    from agileflight.progress import progress

    assert progress(quiet=True).disable
    assert progress().disable == (not sys.stderr.isatty())


def test_eval_gate_distance_cap_is_checked_and_recorded(capsys):
    line = _one_error_line(_cli("eval", "--checkpoint", "models/st_splits/model.pt", "--tracks", "splits",
                                "--gate-distance-cap", "-1"))
    assert "--gate-distance-cap" in line
    from agileflight.cli import main

    assert main(["eval", "--checkpoint", str(ROOT / "models" / "st_splits" / "model.pt"), "--tracks", "splits",
                 "--runs", "2", "--steps", "20", "--gate-distance-cap", "10", "--json", "-"]) == 0
    assert json.loads(capsys.readouterr().out)["gate_distance_cap"] == 10.0
