"""scripts/far_side.py: an evaluation's success grouped by the gates each track enters from their
far side (agileflight.tracks.geometry.far_side_entries)."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from agileflight.tracks.io import save_track
from agileflight.tracks.track import Track

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import far_side  # noqa: E402

SQUARE = np.array([[5, 0, 2], [10, 5, 2], [5, 10, 2], [0, 5, 2]], float)


def square(name: str, yaws) -> Track:
    return Track(name, SQUARE.copy(), np.array(yaws, float), 1.5, np.array([-5, -5, 0, 15, 15, 6], float),
                 np.array([5.0, -2.0, 2.0]), 0.0)


def test_tracks_are_grouped_by_their_far_side_gates(tmp_path):
    save_track(square("round", [0.0, np.pi / 2, np.pi, -np.pi / 2]), tmp_path / "round.yaml")
    save_track(square("one-back", [0.0, np.pi / 2, 0.0, -np.pi / 2]), tmp_path / "one-back.yaml")  # gate 2 turned
    result = tmp_path / "eval.json"
    result.write_text(json.dumps({"tracks": [{"name": "round", "success_rate": 1.0},
                                             {"name": "one-back", "success_rate": 0.2}]}))
    out = far_side.by_far_side([(str(result), str(tmp_path / "*.yaml"))])
    assert out["groups"]["none"] == {"tracks": 1, "success": 1.0}
    assert out["groups"]["one"] == {"tracks": 1, "success": 0.2}
    assert out["groups"]["two or more"] == {"tracks": 0, "success": None}
    assert {t["track"]: t["far_side"] for t in out["tracks"]} == {"round": 0, "one-back": 1}


def test_a_track_the_evaluation_did_not_fly_is_an_error(tmp_path):
    save_track(square("round", [0.0, np.pi / 2, np.pi, -np.pi / 2]), tmp_path / "round.yaml")
    result = tmp_path / "eval.json"
    result.write_text(json.dumps({"tracks": [{"name": "other", "success_rate": 1.0}]}))
    with pytest.raises(SystemExit, match="no result for track round"):
        far_side.by_far_side([(str(result), str(tmp_path / "*.yaml"))])
