"""The racing task: reward terms, observation layout, laps, resets; hand-computed numbers."""
import math

import numpy as np
import pytest
import torch

from agileflight.envs.observation import gate_corners
from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.envs.reward import RewardConfig, StepOutcome, reward_terms
from agileflight.tracks.track import Track


def test_each_reward_term_by_hand():
    cfg = RewardConfig()
    a = torch.tensor([[0.2, 0.1, -0.1, 0.05]])
    t = reward_terms(cfg, StepOutcome(
        dist_before=torch.tensor([5.0]), dist_after=torch.tensor([4.7]), passed=torch.tensor([True]),
        error=torch.tensor([0.3]), crashed=torch.tensor([True]),
        omega=torch.tensor([[5.0, -2.0, 3.0]]), max_rates=torch.tensor([10.0, 10.0, 4.0]),
        action=a, action_filtered=torch.zeros(1, 4),
    ), half_size=torch.tensor([0.75]))
    assert t["progress"].item() == pytest.approx(0.3, abs=1e-6)
    assert t["gate_pass"].item() == pytest.approx(1.0 * (1 - 0.3 / 0.75))
    assert t["crash"].item() == -4.0
    assert t["body_rate"].item() == pytest.approx(-0.001 * (0.25 + 0.04))
    cmd = lambda d: 0.01 * abs(d) + d * d  # noqa: E731
    expected = -0.0001 * cmd(0.2) - 0.0002 * (cmd(0.1) + cmd(-0.1)) - 0.0002 * cmd(0.05)
    assert t["command"].item() == pytest.approx(expected, rel=1e-5)


def test_no_pass_pays_nothing_and_lowpass_gain():
    cfg = RewardConfig()
    t = reward_terms(cfg, StepOutcome(dist_before=torch.tensor([1.0]), dist_after=torch.tensor([1.0]),
                                      passed=torch.tensor([False]), error=torch.tensor([0.0]),
                                      crashed=torch.tensor([False]), omega=torch.zeros(1, 3), max_rates=torch.ones(3),
                                      action=torch.zeros(1, 4), action_filtered=torch.zeros(1, 4)),
                     half_size=torch.tensor([0.75]))
    assert all(v.item() == 0 for v in t.values())
    assert cfg.lowpass_gain(0.02) == pytest.approx(1 - math.exp(-2 * math.pi * 6 * 0.02))


def line_track():
    """Two gates 10 m apart on the x axis, passed +x then -x; start 2 m behind gate 0."""
    return Track("line", positions=[[0.0, 0, 3], [10.0, 0, 3]], yaws=[0.0, math.pi], gate_size=1.5,
                 bounds=[-20, -20, 0, 30, 20, 10], start_position=[-2.0, 0, 3], start_yaw=0.0)


def test_observation_layout_at_the_start():
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0)), [line_track()])
    obs = env.reset(training=False)[0]
    assert obs.shape == (40,)
    assert torch.allclose(obs[:6], torch.tensor([1.0, 0, 0, 0, 1, 0]))  # identity attitude columns
    assert torch.allclose(obs[6:12], torch.zeros(6))
    assert obs[12].item() == pytest.approx(env.hover_action[0].item())
    # top-left corner of gate 0 seen from the start: 2 m ahead, 0.75 m left, 0.75 m up
    assert torch.allclose(obs[16:19], torch.tensor([2.0, 0.75, 0.75]), atol=1e-5)
    # gate 1 faces -x, so its top-left corner (left of -x is -y) lies at y = -0.75
    c = gate_corners(env.gates)[0]
    assert torch.allclose(obs[28:31], c[1, 0] - c[0, 0], atol=1e-5)
    assert torch.allclose(c[1, 0], torch.tensor([10.0, -0.75, 3.75]), atol=1e-5)


def teleport_through(env, gate_x, direction):
    """Put the drone just before a gate plane moving through it; one step crosses it."""
    s = env.sim.state
    s.pos[0] = torch.tensor([gate_x - 0.05 * direction, 0.0, 3.0])
    s.vel[0] = torch.tensor([5.0 * direction, 0.0, 0.0])
    s.quat[0] = torch.tensor([1.0, 0, 0, 0])
    s.omega[0] = 0.0
    env.dist[0] = 0.05
    a = torch.zeros(1, 4)
    a[0, 0] = env.hover_action[0]
    return env.step(a)


def coast(env, steps):
    a = torch.zeros(1, 4)
    a[0, 0] = env.hover_action[0]
    for _ in range(steps):
        s = env.sim.state
        s.pos[0] = torch.tensor([5.0, 5.0, 3.0])  # away from every gate
        s.vel[0] = 0.0
        env.step(a)


def test_laps_are_timed_between_passes_of_gate_0():
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0)), [line_track()])
    env.reset(training=False)
    _, r, *_ , info = teleport_through(env, 0.0, +1)
    assert info["passed"][0] and not info["lap_done"][0]
    assert r[0].item() > 0.9  # the pass term, at a centred crossing
    coast(env, 49)
    _, _, _, _, info = teleport_through(env, 10.0, -1)
    assert info["passed"][0]
    coast(env, 99)
    _, _, _, _, info = teleport_through(env, 0.0, +1)
    assert info["lap_done"][0]
    assert info["lap_time"][0].item() == pytest.approx(150 * 0.02, abs=1e-4)  # steps 1 -> 151
    assert info["ep_laps"][0].item() == 1 and info["ep_gates"][0].item() == 3


def test_a_gate_passed_out_of_order_does_not_count():
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0)), [line_track()])
    env.reset(training=False)
    _, _, _, _, info = teleport_through(env, 10.0, -1)  # gate 1 first
    assert not info["passed"][0]
    assert env.next_gate[0].item() == 0


def test_crash_terminates_and_truncation_is_not_a_crash():
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0), max_steps=5), [line_track(), line_track()])
    env.reset(training=False)
    env.sim.state.pos[1, 2] = 0.1  # on the ground
    a = torch.zeros(2, 4)
    a[:, 0] = env.hover_action
    *_, term, trunc, info = env.step(a)
    assert term.tolist() == [False, True] and info["crash_cause"][1].item() == 2
    assert info["ep_return"][1].item() <= -4.0
    for _ in range(4):
        _, _, term, trunc, info = env.step(a)
    assert trunc[0] and not term[0]
    assert torch.allclose(info["final_obs"][0, 6:9], torch.zeros(3), atol=0.05)


def test_start_jitter_is_bounded_and_seeded():
    cfg = EnvConfig()
    a = RacingEnv(cfg, [line_track()] * 200, seed=4)
    b = RacingEnv(cfg, [line_track()] * 200, seed=4)
    a.reset(training=False)
    b.reset(training=False)
    d = a.sim.state.pos - torch.tensor([-2.0, 0, 3])
    assert torch.equal(a.sim.state.pos, b.sim.state.pos)
    assert d[:, 0].abs().max() <= 0.8 + 1e-6 and d[:, 1].abs().max() <= 0.8 + 1e-6
    assert d[:, 2].abs().max() <= 0.6 + 1e-6
    assert d[:, 0].abs().max() > 0.7 and d[:, 1].abs().max() > 0.7 and d[:, 2].abs().max() > 0.5  # it does jitter


def test_set_tracks_replaces_one_slot_only():
    env = RacingEnv(EnvConfig(), [line_track(), line_track()])
    env.reset()
    before = env.gates.centers[0].clone()
    other = Track("o", positions=[[1.0, 1, 2], [5, 5, 2], [9, 1, 2]], yaws=[0.0, 0.0, 0.0], gate_size=1.5,
                  bounds=[-20, -20, 0, 30, 20, 10], start_position=[-1, 1, 2], start_yaw=0.0)
    env.set_tracks([1], [other])
    assert torch.equal(env.gates.centers[0], before)
    assert env.gates.count.tolist() == [2, 3]
    assert torch.allclose(env.gates.centers[1, 2], torch.tensor([9.0, 1, 2]))
    assert np.allclose(env.start_pos[1].numpy(), [-1, 1, 2])


def test_bad_action_shape():
    env = RacingEnv(EnvConfig(), [line_track()])
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step(torch.zeros(2, 4))


def test_opening_distance_by_hand():
    from agileflight.sim.gates import opening_distance
    center = torch.tensor([[0.0, 0.0, 3.0]]).expand(4, 3)
    yaw = torch.zeros(4)
    half = torch.full((4,), 0.45)
    pos = torch.tensor([[-2.0, 0.0, 3.0],     # straight in front of the centre: 2 m
                        [-1.0, 1.0, 3.0],     # 1 m in front, 1 m left: 0.55 m beyond the square's edge
                        [0.0, 0.3, 3.2],      # inside the square, in its plane: 0
                        [3.0, -0.45, 2.0]])   # behind it, 0.55 m below its lower edge
    expected = [2.0, math.hypot(1.0, 0.55), 0.0, math.hypot(3.0, 0.55)]
    assert opening_distance(pos, center, yaw.cos(), yaw.sin(), half).tolist() == pytest.approx(expected, abs=1e-6)
    # the pass direction turns the square with it: the gate facing +y has its sides along x
    up = torch.tensor([math.pi / 2])
    d = opening_distance(torch.tensor([[1.0, -1.0, 3.0]]), center[:1], up.cos(), up.sin(), half[:1])
    assert d.item() == pytest.approx(math.hypot(1.0, 0.55), abs=1e-6)


def test_progress_to_the_opening_pays_an_off_centre_pass_in_full():
    """From 1 m in front of gate 0 through its plane: toward the centre, a pass 0.4 m to the
    side earns less progress than a centred one; toward the opening (0.75 - 0.15 m of half
    side) both earn the same 0.95 m."""
    def progress(progress_to, lateral):
        cfg = EnvConfig(start_jitter=(0, 0, 0), reward=RewardConfig(progress_to=progress_to))
        env = RacingEnv(cfg, [line_track()])
        env.reset(training=False)
        start = torch.tensor([[-1.0, lateral, 3.0]])
        env.dist[0] = env._gate_distance(start, env.next_gate, torch.arange(1))[0]
        total = 0.0
        for x in (-0.5, 0.05):  # each step moves 0.1 m; the second crosses the gate's plane
            s = env.sim.state  # the simulator's state is a new object after each step
            s.pos[0] = torch.tensor([x - 0.1, lateral, 3.0])
            s.vel[0] = torch.tensor([5.0, 0.0, 0.0])
            s.quat[0] = torch.tensor([1.0, 0, 0, 0])
            s.omega[0] = 0.0
            a = torch.zeros(1, 4)
            a[0, 0] = env.hover_action[0]
            _, _, _, _, info = env.step(a)
            total += info["terms"]["progress"][0].item()
        assert info["passed"][0]
        return total

    assert progress("centre", 0.0) == pytest.approx(0.95, abs=0.01)
    assert progress("centre", 0.4) == pytest.approx(math.hypot(1.0, 0.4) - math.hypot(0.05, 0.4), abs=0.01)
    assert progress("opening", 0.0) == pytest.approx(0.95, abs=0.01)
    assert progress("opening", 0.4) == pytest.approx(0.95, abs=0.01)
    with pytest.raises(ValueError, match="progress_to"):
        RewardConfig(progress_to="edge")
