"""scripts/segment_times.py: the segment times of the flying laps, read from the gate passes, and
where each gate was passed (agileflight.tracks.geometry.gate_offsets)."""
import sys
from pathlib import Path

import numpy as np

from agileflight.tracks.geometry import gate_offsets

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import segment_times as st  # noqa: E402


def test_flying_laps_skip_the_first_lap_and_time_each_segment():
    passed = np.full(40, -1)
    # lap 1 (from the start): gates 0, 1, 2 at steps 2, 5, 9; lap 2: 0 at 12, 1 at 14, 2 at 20; 0 at 23
    for step, gate in ((2, 0), (5, 1), (9, 2), (12, 0), (14, 1), (20, 2), (23, 0), (30, 1)):
        passed[step] = gate
    laps = st.flying_laps(passed, 3, 0.5)
    assert len(laps) == 1  # the lap from step 2 is the first; the one from 23 is not complete
    np.testing.assert_allclose(laps[0][0], [1.0, 3.0, 1.5])
    assert list(laps[0][1]) == [12, 14, 20]


def test_a_lap_with_a_gate_missing_is_not_a_lap():
    passed = np.full(30, -1)
    for step, gate in ((1, 0), (3, 1), (5, 2), (7, 0), (9, 2), (11, 0), (13, 1)):
        passed[step] = gate
    assert st.flying_laps(passed, 3, 0.1) == []


def test_gate_offsets_are_across_the_pass_direction_and_up():
    positions = [[0.0, 0.0, 2.0], [5.0, 0.0, 2.0]]
    yaws = [0.0, np.pi / 2]  # through gate 0 along +x, through gate 1 along +y
    pos = np.array([[0.0, 0.3, 2.5], [5.2, 0.0, 1.9]])
    np.testing.assert_allclose(gate_offsets(pos, positions, yaws), [[0.3, 0.5], [-0.2, -0.1]], atol=1e-9)
