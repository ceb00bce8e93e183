"""The spline generator (the paper's Algorithm), the uniform baseline and the validator."""
from __future__ import annotations

import dataclasses
import math
from collections import Counter

import numpy as np
import pytest
from scipy.integrate import quad

from agileflight.tracks import geometry
from agileflight.tracks.generate import STREAM_TEST, STREAM_TRAIN, TrackGenerator, make_generator
from agileflight.tracks.spline import (ACCEPTANCE, SplineGeneratorConfig, TrackGenerationError, arc_length_table,
                                       generate_spline_track, place_gates, refit, sample_control_points)
from agileflight.tracks.track import Track
from agileflight.tracks.uniform import UniformGeneratorConfig, generate_uniform_track
from agileflight.tracks.validate import CHECK_NAMES, CheckConfig, check_track

CFG = SplineGeneratorConfig.from_yaml()
SEEDS = range(24)


@pytest.fixture(scope="module")
def tracks():
    gen = make_generator("spline")
    return [gen(s) for s in SEEDS]


def test_config_file_matches_dataclass_defaults():
    assert CFG == SplineGeneratorConfig()
    assert UniformGeneratorConfig.from_yaml() == UniformGeneratorConfig()
    assert CheckConfig.from_yaml() == CheckConfig()
    # the checks are no stricter than the generator, so every generated track passes them
    checks, gen = CheckConfig.from_yaml(), CFG.check_config()
    assert checks.kappa_max >= gen.kappa_max and checks.reach_kappa_max >= gen.reach_kappa_max
    assert checks.gate_spacing_min <= gen.gate_spacing_min and checks.boundary_padding <= gen.boundary_padding
    assert checks.clearance <= gen.clearance and checks.frame_width <= gen.frame_width


def test_deterministic_per_seed_and_streams_differ(tracks):
    gen = make_generator("spline")
    again = gen(5)
    assert again.positions.tolist() == tracks[5].positions.tolist()
    assert again.spline.tolist() == tracks[5].spline.tolist()
    assert tracks[5].positions.tolist() != tracks[6].positions.tolist()
    test = TrackGenerator("spline", CFG, STREAM_TEST)(5)
    assert test.positions.tolist() != tracks[5].positions.tolist()
    assert STREAM_TRAIN != STREAM_TEST


def test_gate_count_drawn_from_six_to_eight(tracks):
    counts = Counter(t.num_gates for t in tracks)
    assert set(counts) == {6, 7, 8}


def test_every_constraint_holds(tracks):
    b = np.asarray(CFG.bounds)
    half = CFG.gate_size / 2 + CFG.frame_width
    for t in tracks:
        d, _, _ = geometry.pairwise_min_distance(t.positions)
        assert d >= CFG.gate_spacing_min
        xy = t.positions[:, :2]
        assert np.all(xy >= b[:2] + CFG.boundary_padding) and np.all(xy <= b[3:5] - CFG.boundary_padding)
        z = t.positions[:, 2]
        assert np.all(z >= b[2] + half - 1e-9) and np.all(z <= b[5] - half + 1e-9)
        assert np.all(t.start_position >= b[:3]) and np.all(t.start_position <= b[3:])
        assert geometry.polyline_curvature(t.spline).max() <= CFG.kappa_max
        # start: 2 m behind gate 0 along its negative pass direction, with gate 0's yaw
        np.testing.assert_allclose(t.start_position, t.positions[0] - 2.0 * t.pass_directions[0], atol=2e-6)
        assert abs(t.start_yaw - t.yaws[0]) < 1e-12
        assert all(r.ok for r in check_track(t)), [str(r) for r in check_track(t) if not r.ok]


def test_control_points_spacing_and_recentring(tracks):
    centre = (np.asarray(CFG.bounds[:3]) + np.asarray(CFG.bounds[3:])) / 2
    for t in tracks[:8]:
        ctrl = np.asarray(t.meta["control_points"])
        assert CFG.num_control_points[0] <= len(ctrl) <= CFG.num_control_points[1]
        d, _, _ = geometry.pairwise_min_distance(ctrl[:, :2])
        assert d >= CFG.control_spacing_min
        np.testing.assert_allclose(ctrl.mean(axis=0), centre, atol=1e-5)


def test_control_point_sampling_respects_padding():
    rng = np.random.default_rng(0)
    cfg = dataclasses.replace(CFG, control_spacing_min=1.0)
    pts = sample_control_points(cfg, rng, 6)
    assert pts is not None and len(pts) == 6


def test_equal_arc_length_spacing_yaw_tangent_and_closure(tracks):
    for t in tracks[:8]:
        spl = refit(t)
        n = t.num_gates
        speed = lambda u: float(np.linalg.norm(spl(u, nu=1)))  # noqa: E731
        _, _, params = place_gates(spl, n, CFG)
        # arc length between consecutive gates by adaptive quadrature, independent of the table
        seg = [quad(speed, params[i], params[i + 1] if i + 1 < n else 1.0, limit=200)[0] for i in range(n)]
        total = sum(seg)
        assert total == pytest.approx(t.meta["arc_length"], rel=1e-3)
        assert max(abs(s - total / n) for s in seg) <= 0.05 * total / n
        # yaw is the tangent's heading at each gate
        tan = spl(params, nu=1)
        assert np.abs(_wrap(t.yaws - np.arctan2(tan[:, 1], tan[:, 0]))).max() < 1e-5
        # gates lie on the spline (up to the altitude clamp)
        np.testing.assert_allclose(t.positions[:, :2], spl(params)[:, :2], atol=2e-6)
        # closed and periodic: value and derivatives up to k-1 agree at u = 0 and u = 1
        for nu in range(CFG.degree):
            np.testing.assert_allclose(spl(0.0, nu=nu), spl(1.0, nu=nu), atol=1e-6 * (1 + np.abs(spl(0.0, nu=nu)).max()))
        gap = np.linalg.norm(t.spline[0] - t.spline[-1])
        step = np.linalg.norm(np.diff(t.spline, axis=0), axis=1)
        assert gap == pytest.approx(step.mean(), rel=0.05)


def test_yaw_agrees_with_stored_spline(tracks):
    for t in tracks[:8]:
        for p, yaw in zip(t.positions, t.yaws):
            k = int(np.argmin(np.linalg.norm(t.spline[:, :2] - p[:2], axis=1)))
            d = t.spline[(k + 1) % len(t.spline)] - t.spline[k - 1]
            assert abs(_wrap(yaw - math.atan2(d[1], d[0]))) < math.radians(3)


def test_arc_length_table_matches_quadrature():
    spl = refit(make_generator("spline")(0))
    _, s = arc_length_table(spl, CFG.arc_length_samples)
    exact = quad(lambda u: float(np.linalg.norm(spl(u, nu=1))), 0, 1, limit=200)[0]
    assert s[-1] == pytest.approx(exact, rel=1e-3)


def test_fails_after_max_attempts_naming_the_constraint():
    tiny = dataclasses.replace(CFG, bounds=(-3.0, -3.0, 0.0, 3.0, 3.0, 6.0), max_attempts=30)
    with pytest.raises(TrackGenerationError, match="control-point spacing") as e:
        generate_spline_track(tiny, np.random.default_rng(0))
    assert "30 attempts" in str(e.value) and e.value.constraint == "control-point spacing"
    far = dataclasses.replace(CFG, gate_spacing_min=40.0, max_attempts=30)
    with pytest.raises(TrackGenerationError, match="'gate spacing' kept failing") as e:
        generate_spline_track(far, np.random.default_rng(0))
    assert e.value.failures["gate spacing"] == 30
    flat = dataclasses.replace(CFG, bounds=(-10.0, -8.0, 0.0, 14.0, 9.0, 1.0), max_attempts=20)
    with pytest.raises(TrackGenerationError):
        generate_spline_track(flat, np.random.default_rng(0))


def test_uniform_baseline():
    cfg = UniformGeneratorConfig.from_yaml()
    gen = make_generator("uniform")
    ts = [gen(s) for s in range(30)]
    assert gen(7).positions.tolist() == ts[7].positions.tolist()
    yaws = np.concatenate([t.yaws for t in ts])
    assert yaws.min() >= -math.pi and yaws.max() < math.pi + 1e-9
    assert yaws.std() > 1.5  # spread over the circle, not tangent to anything
    for t in ts:
        assert t.spline is None and cfg.num_gates[0] <= t.num_gates <= cfg.num_gates[1]
        only = ["gate spacing", "gates in padded bounds", "gate altitude", "start in bounds"]
        assert all(r.ok for r in check_track(t, cfg.check_config(), only=only))
    with pytest.raises(TrackGenerationError, match="gate spacing"):
        generate_uniform_track(dataclasses.replace(cfg, gate_spacing_min=30.0, max_attempts=20), np.random.default_rng(0))


# ---------------------------------------------------------------- the validator, one check at a time
def _track(positions, yaws_deg, **kw) -> Track:
    t = Track(name="t", positions=np.array(positions, float), yaws=np.radians(yaws_deg), gate_size=1.5,
              bounds=np.array([-10, -8, 0, 14, 9, 6.0]), start_position=np.zeros(3), start_yaw=0.0, **kw)
    t.start_position, t.start_yaw = t.default_start()
    return t


SQUARE = ([[-5, -4, 2], [5, -4, 2], [5, 4, 2], [-5, 4, 2]], [0, 90, 180, -90])


def _failing(t, **cfg):
    return {r.name for r in check_track(t, CheckConfig(**cfg)) if not r.ok}


def test_validator_square_passes_every_check():
    assert _failing(_track(*SQUARE)) == set()
    assert len(check_track(_track(*SQUARE))) == len(CHECK_NAMES)


def test_validator_each_failure():
    pos, yaw = SQUARE
    assert _failing(_track(pos, yaw), num_gates=(6, 8)) == {"gate count"}
    assert "gate spacing" in _failing(_track(pos + [[-5, -3, 2]], yaw + [0]))
    assert _failing(_track([[-9, -4, 2]] + pos[1:], yaw)) >= {"gates in padded bounds"}
    assert _failing(_track([[-5, -4, 0.6]] + pos[1:], yaw)) >= {"gate altitude"}
    t = _track(*SQUARE)
    t.start_position = np.array([-5.0, -9.0, 2.0])
    assert "start in bounds" in _failing(t)
    # gate 1 faces back towards gate 0: no gentle turn joins them
    assert "consecutive gates reachable" in _failing(_track(pos, [0, 180, 180, -90]))
    assert "consecutive gates reachable" in _failing(_track([pos[0], [-2.5, -4, 2]] + pos[2:], [0, 180, 180, -90]))
    # a path through the ring of gate 0's frame (0.85 m beside its centre): not clear
    loop = geometry.resample_closed(np.array([[-7, -3.15, 2], [7, -3.15, 2], [7, 5, 2], [-7, 5, 2]], float), 200)
    assert "path clear of frames" in _failing(_track(pos, yaw, spline=loop))
    u = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    inside = np.stack([5 * np.cos(u), 4 * np.sin(u), np.full_like(u, 2.0)], 1)  # 1.9 m from every gate
    assert "path clear of frames" not in _failing(_track(pos, yaw, spline=inside))


def test_validator_spline_checks():
    u = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    circle = np.stack([5 * np.cos(u), 4 * np.sin(u), np.full_like(u, 2.0)], 1)
    pos, yaw = SQUARE
    ok = _track(pos, yaw, spline=circle)
    assert {"spline curvature", "spline in bounds"} & _failing(ok) == set()
    kinked = circle.copy()
    kinked[50] += [0.0, 1.0, 0.0]
    assert "spline curvature" in _failing(_track(pos, yaw, spline=kinked))
    low = circle.copy()
    low[:, 2] = 0.1
    assert "spline in bounds" in _failing(_track(pos, yaw, spline=low))


def test_frame_distance_geometry():
    c, y = np.zeros((1, 3)), np.zeros(1)
    pts = np.array([[0, 0, 0], [0, 0.8, 0], [0, 0, 2.0], [1, 0, 0], [0, 1.0, 0.5]], float)
    d = geometry.frame_distance(pts, c, y, 0.75, 0.25)[:, 0]
    np.testing.assert_allclose(d, [0.75, 0.0, 1.0, np.hypot(1, 0.75), 0.0])


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("check", ["spline curvature", "gates in padded bounds", "path clear of frames"])
def test_a_skipped_check_lets_through_tracks_that_fail_it(check):
    skipping = dataclasses.replace(CFG, skip_checks=(check,))
    failing = 0
    for seed in range(60):
        t = generate_spline_track(skipping, np.random.default_rng(seed))
        failing += not check_track(t, CFG.check_config(), only=[check])[0].ok
        others = [r for r in check_track(t, CFG.check_config(), only=[c for c in ACCEPTANCE if c != check]) if not r.ok]
        assert not others, (seed, others)  # every other check still holds
    assert failing > 0
    with pytest.raises(ValueError, match="skip_checks"):
        SplineGeneratorConfig(skip_checks=("curvy",))


def test_turn_backs_flags_a_hairpin_and_a_gate_entered_from_its_far_side():
    # a square flown counter-clockwise, a gate mid-side along the way: no turn-backs
    sq = np.array([[5, 0, 2], [10, 5, 2], [5, 10, 2], [0, 5, 2]], float)
    assert not geometry.turn_backs(sq, np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])).any()
    # a hairpin: gate 1 beside gate 0 and a little behind it, passed the other way
    hp = np.array([[0, 0, 2], [-1, 3, 2], [-8, 3, 2], [-7, 0, 2]], float)
    flags = geometry.turn_backs(hp, np.array([0.0, np.pi, np.pi, 0.0]))
    assert flags.tolist() == [True, False, True, False]
    # gate 2 of the square turned round: it must be entered from its far side
    flags = geometry.turn_backs(sq, np.array([0.0, np.pi / 2, 0.0, -np.pi / 2]))
    assert flags.tolist() == [False, True, True, False]


def test_far_side_entries_flag_only_a_gate_that_faces_away_from_the_way_to_it():
    sq = np.array([[5, 0, 2], [10, 5, 2], [5, 10, 2], [0, 5, 2]], float)
    assert not geometry.far_side_entries(sq, np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])).any()
    # a hairpin turns back after gate 0 but enters gate 1 from its near side
    hp = np.array([[0, 0, 2], [-1, 3, 2], [-8, 3, 2], [-7, 0, 2]], float)
    assert not geometry.far_side_entries(hp, np.array([0.0, np.pi, np.pi, 0.0])).any()
    # gate 2 of the square turned round: only the way onto it (pair 1, 2) enters from the far side
    flags = geometry.far_side_entries(sq, np.array([0.0, np.pi / 2, 0.0, -np.pi / 2]))
    assert flags.tolist() == [False, True, False, False]
    # two gates stacked one above the other: no horizontal way, no flag
    st = np.array([[0, 0, 1], [0, 0, 3], [5, 5, 2], [-5, 0, 2]], float)
    assert not geometry.far_side_entries(st, np.array([0.0, 0.0, np.pi / 2, np.pi])).any()
