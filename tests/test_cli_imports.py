"""The command line's layering: `agileflight --help` and the library's commands import neither
Zenoh nor services/ (nor torch, for help: it takes seconds to import); the cluster's commands
reach their service only when they run."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("argv", [["--help"], ["tracks", "--help"], ["bench", "--help"], ["train", "--help"]])
def test_help_imports_no_zenoh_and_no_services(argv):
    code = ("import sys, agileflight.cli as cli\n"
            f"try:\n    cli.main({argv!r})\nexcept SystemExit:\n    pass\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('zenoh', 'services', 'torch'))\n"
            "assert not bad, bad\n")
    r = run_python(code)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "usage: agileflight" in r.stdout


def test_build_parser_for_help_imports_no_zenoh():
    r = run_python("import agileflight.cli, sys; agileflight.cli.build_parser(['--help']); "
                   "assert 'zenoh' not in sys.modules")
    assert r.returncode == 0, r.stderr[-2000:]


def test_tracks_command_runs_without_zenoh(tmp_path):
    code = ("import sys, agileflight.cli as cli\n"
            f"rc = cli.main(['tracks', 'generate', '--generator', 'spline', '--count', '1', '--seed', '1', "
            f"'--out', {str(tmp_path / 'out')!r}])\n"
            "assert rc == 0, rc\n"
            "assert 'zenoh' not in sys.modules and 'services' not in sys.modules\n")
    r = run_python(code)
    assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.parametrize("argv, expect", [
    (["learner", "--help"], ["usage: agileflight learner", "--config", "--fresh"]),
    (["worker", "--help"], ["usage: agileflight worker", "--count", "--envs"]),
    (["task-manager", "--help"], ["usage: agileflight task-manager", "--config"]),
    (["router", "--help"], ["usage: agileflight router", "--listen"]),
    (["status", "--help"], ["usage: agileflight status", "--watch", "--json"]),
    (["pull", "--help"], ["usage: agileflight pull", "--best", "--out"]),
    (["bench", "cluster", "--help"], ["usage: agileflight bench cluster", "--workers", "--lags", "--json"]),
])
def test_cluster_commands_reach_their_service(argv, expect):
    r = subprocess.run([sys.executable, "-m", "agileflight.cli", *argv], cwd=ROOT, capture_output=True, text=True,
                       timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr[-2000:]
    for s in expect:
        assert s in r.stdout, (s, r.stdout[-2000:])


def test_a_bad_service_argument_is_the_services_usage_error():
    r = subprocess.run([sys.executable, "-m", "agileflight.cli", "pull", "--no-such-flag"], cwd=ROOT,
                       capture_output=True, text=True, timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 2 and "agileflight pull" in r.stderr
