"""Track families beyond the spline generator, the out-of-family test set, the training mix
and the validation set that picks checkpoints."""
from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from agileflight.config import ConfigError

from agileflight.tracks.families import (FAMILIES, FLYABLE, FamilyConfig, generate_family_track, make_track,
                                         out_of_family)
from agileflight.tracks import geometry
from agileflight.tracks.generate import STREAM_VAL, MixedGenerator, TrackGenerator, load_generator_config, make_generator
from agileflight.tracks.spline import ACCEPTANCE
from agileflight.tracks.testset import (OOF_COUNTS, TOLERANCE, TestSet, build_oof_testset, build_testset,
                                        build_validation_set, load_testset, published_tracks)
from agileflight.tracks.validate import check_track

CFG = FamilyConfig()
SPLINE_CHECKS = load_generator_config("spline").check_config()


@pytest.mark.parametrize("family", FAMILIES)
def test_each_family_is_deterministic_flyable_and_out_of_family(family):
    for seed in range(5):
        a = generate_family_track(family, CFG, np.random.default_rng(seed), require_out_of=SPLINE_CHECKS)
        b = generate_family_track(family, CFG, np.random.default_rng(seed), require_out_of=SPLINE_CHECKS)
        assert a.positions.tolist() == b.positions.tolist() and a.yaws.tolist() == b.yaws.tolist()
        assert all(r.ok for r in check_track(a, CFG.check_config(), only=FLYABLE)), family
        fails = out_of_family(a, SPLINE_CHECKS)
        assert fails and fails == a.meta["out_of_family"]
        assert a.meta["generator"] == family


def test_a_spline_generator_track_is_in_family():
    for seed in range(5):
        assert out_of_family(make_generator("spline")(seed), SPLINE_CHECKS) == []


def test_elements_tracks_carry_racing_elements_and_split_s_pairs_are_stacked():
    seen: Counter = Counter()
    for seed in range(40):
        t = generate_family_track("elements", CFG, np.random.default_rng(seed))
        kinds = t.meta["elements"]
        seen.update(kinds)
        assert any(k not in ("gate", "none") for k in kinds)
        xy = t.positions[:, :2]
        for i in range(t.num_gates - 1):
            if np.allclose(xy[i], xy[i + 1]):  # a split-S: the lower gate right after the upper one
                dz = t.positions[i, 2] - t.positions[i + 1, 2]
                assert CFG.stack_spacing[0] - 1e-6 <= dz <= CFG.stack_spacing[1] + 1e-6
    assert {"slalom", "s-bend", "ladder", "tight", "split-s"} <= set(seen)


def split_s_pairs(cfg: FamilyConfig, seeds: range) -> list[tuple[float, float]]:
    """(upper z, lower z) of every split-S pair of the elements tracks of these seeds."""
    pairs = []
    for seed in seeds:
        t = generate_family_track("elements", cfg, np.random.default_rng(seed))
        for i in range(t.num_gates - 1):
            if np.allclose(t.positions[i, :2], t.positions[i + 1, :2]):
                pairs.append((float(t.positions[i, 2]), float(t.positions[i + 1, 2])))
    return pairs


def test_stack_top_drop_moves_split_s_pairs_down_and_keeps_the_lower_gate_in_the_arena():
    ceiling = CFG.bounds[5] - CFG.gate_half_height
    floor = CFG.bounds[2] + CFG.gate_half_height
    weights = (0.0, 0.0, 1.0, 0.0, 0.0, 0.0)  # every corner a split-S
    near = split_s_pairs(FamilyConfig(corner_weights=weights), range(30))
    low = split_s_pairs(FamilyConfig(corner_weights=weights, stack_top_drop=(0.0, 2.0)), range(30))
    assert len(near) >= 20 and len(low) >= 20
    assert all(ceiling - 0.5 - 1e-6 <= hi <= ceiling + 1e-6 for hi, _ in near), "the default: near the ceiling"
    assert min(hi for hi, _ in low) < ceiling - 1.0, "a larger drop dives lower"
    for hi, lo in low:
        assert lo >= floor - 1e-6, (hi, lo)
        assert CFG.stack_spacing[0] - 1e-6 <= hi - lo <= CFG.stack_spacing[1] + 1e-6
    # the SplitS layout's pair (3.4 m over 1.42 m) lies inside what the drop draws
    assert any(abs(hi - 3.4) < 0.4 and lo < 1.8 for hi, lo in low)
    with pytest.raises(ConfigError, match="stack_top_drop"):
        FamilyConfig(stack_top_drop=(1.0, 0.5))


def test_mixed_generator_overrides_change_only_the_kind_they_name():
    base = MixedGenerator({"spline": 0.5, "elements": 0.5})
    wide = MixedGenerator({"spline": 0.5, "elements": 0.5},
                          overrides={"elements": ["stack_top_drop=[0.0, 2.0]", "corner_weights=[0, 0, 1, 0, 0, 0]"]})
    assert wide.generators["elements"].cfg.stack_top_drop == (0.0, 2.0)
    assert base.generators["elements"].cfg.stack_top_drop == (0.0, 0.5)
    seeds = range(40)
    assert [base.kind_of(s) for s in seeds] == [wide.kind_of(s) for s in seeds], "the overrides leave the draw alone"
    spline = [s for s in seeds if base.kind_of(s) == "spline"][:3]
    assert all(base(s).positions.tolist() == wide(s).positions.tolist() for s in spline)
    elements = [s for s in seeds if base.kind_of(s) == "elements"][:3]
    assert any(base(s).positions.tolist() != wide(s).positions.tolist() for s in elements)
    with pytest.raises(ConfigError, match="nope"):
        MixedGenerator({"elements": 1.0}, overrides={"elements": ["nope=1"]})


def pair_geometry(t, i: int) -> tuple[float, float, float]:
    """Gate i+1 of track t seen from gate i: the cosine between their pass directions, and its
    offset across and along gate i's pass direction [m]."""
    d = t.pass_directions
    j = (i + 1) % t.num_gates
    off = t.positions[j, :2] - t.positions[i, :2]
    return float((d[i] * d[j]).sum()), abs(d[i, 0] * off[1] - d[i, 1] * off[0]), d[i, 0] * off[0] + d[i, 1] * off[1]


def test_elements_wide_adds_hairpins_two_gates_side_by_side_passed_in_opposite_directions():
    cfg = load_generator_config("elements_wide")
    gen = make_generator("elements_wide")
    hairpins = 0
    for seed in range(30):
        t = gen(seed)
        assert t.meta["generator"] == "elements_wide"
        assert all(r.ok for r in check_track(t, cfg.check_config(), only=FLYABLE))
        assert t.meta.get("hairpins", []) == sorted(t.meta.get("hairpins", []))
        for i in t.meta.get("hairpins", []):
            hairpins += 1
            facing, lateral, _ = pair_geometry(t, i)
            assert facing < -0.95  # passed the other way
            assert cfg.hairpin_width[0] - 0.06 <= lateral <= cfg.hairpin_width[1] + 0.06  # beside it
    assert hairpins >= 5
    assert "hairpin" not in {k for s in range(30) for k in make_generator("elements")(s).meta["elements"]}


def test_elements_loops_turn_back_beyond_a_gate_to_one_beside_it_passed_the_other_way():
    cfg = load_generator_config("elements_loops")
    gen = make_generator("elements_loops")
    loops = 0
    for seed in range(30):
        t = gen(seed)
        assert all(r.ok for r in check_track(t, cfg.check_config(), only=FLYABLE))
        for i in t.meta.get("loops", []):
            loops += 1
            facing, lateral, ahead = pair_geometry(t, i)
            assert facing < -0.85  # passed the other way (+-0.5 rad)
            assert cfg.loop_width[0] - 0.06 <= lateral <= cfg.loop_width[1] + 0.06
            # the U-turn lies beyond the first gate: the second is at most loop_reach - loop_return
            # ahead of it along its axis, and nothing stands between them
            assert ahead <= cfg.loop_reach[1] - cfg.loop_return[0] + 0.06
    assert loops >= 20
    for kind in ("elements", "elements_wide"):
        assert "loop" not in {k for s in range(30) for k in make_generator(kind)(s).meta["elements"]}


def test_turnarounds_put_a_gate_beside_the_way_in_facing_back_entered_from_its_far_side():
    cfg = load_generator_config("elements_loops", overrides=["corner_weights=[0, 0, 0, 0, 0, 1]"])
    gen = TrackGenerator("elements_loops", cfg, STREAM_VAL, prefix="turnaround", salt=(0,))
    turnarounds = far = 0
    for seed in range(20):
        t = gen(seed)
        assert all(r.ok for r in check_track(t, cfg.check_config(), only=FLYABLE))
        flags = geometry.far_side_entries(t.positions, t.yaws)
        for i in t.meta.get("turnarounds", []):
            turnarounds += 1
            far += bool(flags[i - 1])  # the pair from the gate before onto it
    assert turnarounds >= 40
    assert far >= 0.9 * turnarounds
    # weight 0 in every section: the committed kinds never make one
    for kind in ("elements", "elements_wide", "elements_loops"):
        assert not any(make_generator(kind)(s).meta.get("turnarounds") for s in range(30))


def test_element_and_corner_weights_are_checked_by_name():
    with pytest.raises(ValueError, match="corner_weights"):
        FamilyConfig(corner_weights=(0.5, 0.5, 0.0))
    with pytest.raises(ValueError, match="element_weights"):
        FamilyConfig(element_weights=(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="hairpin_width"):
        FamilyConfig(hairpin_width=(4.0, 2.0))


def test_the_flyable_checks_reject_what_they_name():
    t = generate_family_track("polygon", CFG, np.random.default_rng(0))
    close = t.positions.copy()
    close[1] = close[0] + np.array([1.0, 0.0, 0.0])
    bad = make_track(close, t.yaws, CFG, "close", "polygon", spline=None)
    failed = [r.name for r in check_track(bad, CFG.check_config(), only=FLYABLE) if not r.ok]
    assert "gate spacing" in failed
    # the reference path runs through gate 1's frame: 0.875 m to the side, inside the ring
    # between the opening's edge (0.75 m) and the frame's outer edge (1.0 m)
    pos = np.array([[0.0, 0.0, 3.0], [6.0, 0.0, 3.0], [6.0, 6.0, 3.0], [0.0, 6.0, 3.0]])
    yaw = np.array([0.0, 0.0, np.pi, -np.pi / 2])
    line = np.array([[x, 0.875, 3.0] for x in np.linspace(-5, 10, 60)])
    framed = make_track(pos, yaw, CFG, "framed", "polygon", spline=line)
    assert [r.name for r in check_track(framed, CFG.check_config(), only=["path clear of frames"]) if not r.ok]
    shifted = make_track(pos, yaw, CFG, "clear", "polygon", spline=line + np.array([0.0, -0.875, 0.0]))
    assert all(r.ok for r in check_track(shifted, CFG.check_config(), only=["path clear of frames"]))


def test_spline_wide_uses_the_informed_algorithm_with_looser_limits():
    wide = load_generator_config("spline_wide")
    assert wide.kappa_max > SPLINE_CHECKS.kappa_max and wide.num_gates[1] > SPLINE_CHECKS.num_gates[1]
    gen = make_generator("spline_wide")
    tracks = [gen(s) for s in range(30)]
    assert all(all(r.ok for r in check_track(t, wide.check_config())) for t in tracks)
    assert any(out_of_family(t, SPLINE_CHECKS) for t in tracks)  # it reaches past the paper's family


def test_mixed_generator_follows_its_weights_and_is_deterministic():
    mix = MixedGenerator({"spline": 0.5, "elements": 0.25, "spline_wide": 0.25})
    kinds = Counter(mix.kind_of(s) for s in range(2000))
    assert abs(kinds["spline"] / 2000 - 0.5) < 0.05 and abs(kinds["elements"] / 2000 - 0.25) < 0.05
    assert mix(7).positions.tolist() == mix(7).positions.tolist()
    assert mix(7).meta["generator"] == mix.kind_of(7)
    with pytest.raises(ValueError, match="unknown generator 'nope'"):
        MixedGenerator({"nope": 1.0})
    with pytest.raises(ValueError, match="weights"):
        MixedGenerator({"spline": 0.0})


@pytest.fixture(scope="module")
def oof():
    return build_oof_testset(0)


def test_oof_testset_is_published_layouts_then_families_and_matches_the_committed_files(oof):
    published = published_tracks()
    assert len(published) >= 3 and len(oof) == len(published) + sum(OOF_COUNTS.values()) >= 40
    assert [t.name for t in oof[:len(published)]] == [t.name for t in published]
    committed = load_testset("configs/testset_oof")
    assert [t.name for t in committed] == [t.name for t in oof]
    for a, b in zip(committed, oof):
        assert np.allclose(a.positions, b.positions, atol=1e-6) and np.allclose(a.yaws, b.yaws, atol=1e-6), a.name
    index = json.loads(json.dumps(__import__("yaml").safe_load(open("configs/testset_oof/testset.yaml"))))
    assert index["family"] == "oof"


def test_every_oof_track_is_flyable_and_rejected_by_the_spline_generator(oof):
    flyable = FamilyConfig().check_config()
    for t in oof:
        assert all(r.ok for r in check_track(t, flyable, only=FLYABLE)), t.name
        assert [r for r in check_track(t, SPLINE_CHECKS, only=["gate count", *ACCEPTANCE]) if not r.ok], t.name


def test_validation_set_is_disjoint_from_both_test_sets_and_from_training(oof):
    inf, off = build_validation_set(0)
    assert len(inf) >= 4 and len(off) >= 4
    tests = TestSet(build_testset(0) + oof, 0)
    for t in inf + off:
        assert not tests.contains(t), t.name
        assert t.meta["stream"] == "validation"
    again = build_validation_set(0)
    assert [t.positions.tolist() for t in again[1]] == [t.positions.tolist() for t in off]


def test_a_larger_validation_set_scales_every_part_and_still_avoids_the_test_sets(oof):
    from agileflight.tracks.testset import VAL_COUNTS, VAL_SPLINE

    inf, off = build_validation_set(0)
    inf2, off2 = build_validation_set(0, scale=2)
    assert len(inf2) == 2 * VAL_SPLINE and len(off2) == 2 * sum(VAL_COUNTS.values())
    assert [t.positions.tolist() for t in inf2[:len(inf)]] == [t.positions.tolist() for t in inf]
    tests = TestSet(build_testset(0) + oof, 0)
    assert not any(tests.contains(t) for t in inf2 + off2)
    assert len({t.name for t in inf2 + off2}) == len(inf2) + len(off2)
    with pytest.raises(ValueError, match="scale"):
        build_validation_set(0, scale=0)


def test_training_never_draws_an_oof_test_track(oof):
    from agileflight.tracks.generate import make_mixed_generator

    banned = TestSet(oof[len(published_tracks()):len(published_tracks()) + 3], 0, TOLERANCE)
    gen = make_mixed_generator({"elements": 1.0}, exclude=banned)
    for seed in range(20):
        assert not banned.contains(gen(seed))


def test_a_runs_generator_overrides_name_kinds_it_draws_and_reach_its_task_set(tmp_path):
    from agileflight.training.config import TasksConfig, TrainConfig
    from agileflight.training.tasks import make_taskset

    with pytest.raises(ConfigError, match=r"tasks.generator_overrides.polygon: not a generator this run draws"):
        TasksConfig(generator="mix", mix={"spline": 1.0, "elements": 1.0},
                    generator_overrides={"polygon": {"fill": [0.5, 0.6]}})
    with pytest.raises(ConfigError, match=r"tasks.generator_overrides.elements: expected a mapping"):
        TasksConfig(generator="elements", generator_overrides={"elements": [1, 2]})
    tasks = TasksConfig(generator="mix", mix={"spline": 1.0, "elements": 1.0}, pool_size=2,
                        generator_overrides={"elements": {"stack_top_drop": [0.0, 2.0]}})
    ts = make_taskset(TrainConfig(num_envs=2, tasks=tasks), None)
    try:
        assert ts.source.make_track.generators["elements"].cfg.stack_top_drop == (0.0, 2.0)
    finally:
        ts.close()
