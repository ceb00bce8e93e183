"""`EnvConfig.random_start_gate` (agileflight/envs/racing.py): with that probability a
training episode starts 2 m before a gate drawn uniformly from the track's gates, facing
its pass direction, with that gate next; otherwise at the track's start. Evaluation resets
(`reset(training=False)`) never do. The rate holds for the automatic resets of finished
episodes too.
"""
import math

import numpy as np
import pytest
import torch

from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.tracks.track import Track

SLOTS, RATE = 4000, 0.3


def square() -> Track:
    """Four gates on a 12 m square, passed counter-clockwise; the start is nowhere near 2 m
    behind any gate, so a start tells which way it was placed."""
    pos = [[6.0, 0, 2.5], [0.0, 6, 3.0], [-6.0, 0, 2.0], [0.0, -6, 3.5]]
    yaws = [math.pi / 2, math.pi, -math.pi / 2, 0.0]
    return Track("square", positions=pos, yaws=yaws, gate_size=1.5, bounds=[-10, -10, 0, 10, 10, 6],
                 start_position=[3.0, -3.0, 1.5], start_yaw=0.3)


def classify(env: RacingEnv) -> np.ndarray:
    """Per slot: -1 at the track's start, else the gate it starts before; asserts the pose
    and the next gate that go with it."""
    t = env.tracks[0]
    pos = env.sim.state.pos.double().numpy()
    quat = env.sim.state.quat.double().numpy()
    nxt = env.next_gate.numpy()
    behind = t.positions - 2.0 * t.pass_directions
    kind = np.full(len(pos), -2)
    at_start = np.linalg.norm(pos - t.start_position, axis=1) < 1e-5
    kind[at_start] = -1
    for g in range(t.num_gates):
        kind[np.linalg.norm(pos - behind[g], axis=1) < 1e-5] = g
    assert (kind >= -1).all(), "a start that is neither the track's nor 2 m before a gate"
    yaw = 2 * np.arctan2(quat[:, 3], quat[:, 0])
    want_yaw = np.where(kind < 0, t.start_yaw, t.yaws[np.maximum(kind, 0)])
    assert np.allclose(np.cos(yaw), np.cos(want_yaw), atol=1e-5) and np.allclose(np.sin(yaw), np.sin(want_yaw), atol=1e-5)
    assert np.allclose(quat[:, 1:3], 0.0)  # level
    assert (nxt == np.maximum(kind, 0)).all(), "the gate it starts before is the next gate"
    # the reward's distance to the next gate is reset with the start: 2 m before a gate
    assert np.allclose(env.dist.numpy()[kind >= 0], 2.0, atol=1e-5)
    return kind


def check_rate(kind: np.ndarray, rate: float, num_gates: int) -> None:
    n = len(kind)
    picked = kind >= 0
    sd = math.sqrt(rate * (1 - rate) / n)
    assert abs(picked.mean() - rate) < 4 * sd, picked.mean()
    per_gate = np.bincount(kind[picked], minlength=num_gates) / n
    sd_g = math.sqrt(rate / num_gates * (1 - rate / num_gates) / n)
    assert np.all(np.abs(per_gate - rate / num_gates) < 4 * sd_g), per_gate


def env(rate: float, **kw) -> RacingEnv:
    return RacingEnv(EnvConfig(random_start_gate=rate, start_jitter=(0.0, 0.0, 0.0), **kw), [square()] * SLOTS, seed=5)


def test_training_resets_start_before_a_random_gate_at_the_rate():
    e = env(RATE)
    e.reset(training=True)
    kind = classify(e)
    check_rate(kind, RATE, 4)
    # the observation points at the gate it starts before: its top-left corner from the drone
    obs = e.observation()
    corners = e.corners[torch.arange(SLOTS), e.next_gate, 0]
    assert torch.allclose(obs[:, 16:19], corners - e.sim.state.pos, atol=1e-5)


def test_evaluation_resets_never_start_at_a_random_gate():
    e = env(RATE)
    e.reset(training=False)
    assert (classify(e) == -1).all()
    a = torch.zeros(SLOTS, 4)
    a[:, 0] = e.hover_action
    e.step(a)
    e.sim.state.pos[:, 2] = 0.05  # every drone on the ground: all crash and are reset
    _, _, term, _, _ = e.step(a)
    assert term.all()
    assert (classify(e) == -1).all()  # the automatic resets of an evaluation stay at the start


@pytest.mark.parametrize("rate", [0.0, 1.0])
def test_rate_zero_and_one(rate):
    e = env(rate)
    e.reset(training=True)
    kind = classify(e)
    assert (kind >= 0).all() if rate == 1.0 else (kind == -1).all()


def test_automatic_resets_of_training_episodes_follow_the_rate():
    e = env(RATE, max_steps=1)
    e.reset(training=True)
    a = torch.zeros(SLOTS, 4)
    a[:, 0] = e.hover_action
    _, _, term, trunc, _ = e.step(a)  # one step: every episode is truncated and reset
    assert trunc.all() and not term.any()
    check_rate(classify(e), RATE, 4)


def test_jittered_random_starts_stay_around_the_gate_they_were_drawn_for():
    e = RacingEnv(EnvConfig(random_start_gate=1.0), [square()] * 500, seed=2)
    e.reset(training=True)
    t = e.tracks[0]
    behind = torch.tensor(t.positions - 2.0 * t.pass_directions, dtype=torch.float32)
    d = e.sim.state.pos - behind[e.next_gate]
    jit = torch.tensor(EnvConfig().start_jitter)
    assert (d.abs() <= jit + 1e-5).all()
    assert (d.abs() > 0.5 * jit).any()  # the jitter is applied on top


def wide_square() -> Track:
    """The square in an arena large enough that no random pose is clamped into bounds."""
    t = square()
    t.bounds = np.array([-30.0, -30.0, 0.0, 30.0, 30.0, 12.0])
    return t


def test_random_poses_lie_in_front_of_the_gate_they_were_drawn_for():
    cfg = EnvConfig(random_start_gate=0.3, random_start_pose=0.4, start_jitter=(0.0, 0.0, 0.0))
    e = RacingEnv(cfg, [wide_square()] * SLOTS, seed=7)
    e.reset(training=True)
    t = e.tracks[0]
    pos = e.sim.state.pos.double().numpy()
    quat = e.sim.state.quat.double().numpy()
    k = e.next_gate.numpy()
    at_start = np.linalg.norm(pos - t.start_position, axis=1) < 1e-5
    behind = np.linalg.norm(pos - (t.positions - 2.0 * t.pass_directions)[k], axis=1) < 1e-5
    posed = ~at_start & ~behind
    sd = math.sqrt(0.4 * 0.6 / SLOTS)
    assert abs(posed.mean() - 0.4) < 4 * sd and abs(behind.mean() - 0.3) < 4 * sd
    rel = pos[posed] - t.positions[k[posed]]
    horizontal = np.linalg.norm(rel[:, :2], axis=1)
    lo, hi = cfg.start_pose_distance
    assert (horizontal >= lo - 1e-4).all() and (horizontal <= hi + 1e-4).all()
    assert horizontal.max() > lo + 0.9 * (hi - lo)  # the whole range is used
    assert (np.abs(rel[:, 2]) <= cfg.start_pose_height + 1e-4).all()
    # in front of the gate: within the bearing of its axis, on the side it is entered from
    back = -t.pass_directions[k[posed], :2]
    cos_off = (rel[:, :2] * back).sum(1) / horizontal
    assert (cos_off >= math.cos(math.radians(cfg.start_pose_bearing_deg)) - 1e-4).all()
    yaw = 2 * np.arctan2(quat[posed, 3], quat[posed, 0])
    facing = np.arctan2(-rel[:, 1], -rel[:, 0])
    off = np.angle(np.exp(1j * (yaw - facing)))
    assert (np.abs(off) <= math.radians(cfg.start_pose_heading_deg) + 1e-4).all()
    assert np.abs(off).max() > 0.8 * math.radians(cfg.start_pose_heading_deg)
    assert np.bincount(k[posed], minlength=4).min() > 0.15 * posed.sum()  # every gate is drawn
    assert np.allclose(e.dist.numpy()[posed], np.linalg.norm(rel, axis=1), atol=1e-4)
    e.reset(training=False)
    assert (np.linalg.norm(e.sim.state.pos.double().numpy() - t.start_position, axis=1) < 1e-5).all()


def test_a_bearing_past_90_degrees_puts_poses_behind_the_gate_too():
    cfg = EnvConfig(random_start_pose=1.0, start_pose_bearing_deg=180.0, start_jitter=(0.0, 0.0, 0.0))
    e = RacingEnv(cfg, [wide_square()] * SLOTS, seed=3)
    e.reset(training=True)
    t = e.tracks[0]
    k = e.next_gate.numpy()
    rel = e.sim.state.pos.double().numpy()[:, :2] - t.positions[k, :2]
    ahead = (rel * t.pass_directions[k, :2]).sum(1)  # > 0: past the gate's plane, on its exit side
    assert 0.3 < (ahead > 0).mean() < 0.7
    with pytest.raises(ValueError, match="start_pose_bearing_deg"):
        EnvConfig(start_pose_bearing_deg=181.0)


def test_random_start_rates_are_checked():
    with pytest.raises(ValueError, match="random_start_pose"):
        EnvConfig(random_start_gate=0.6, random_start_pose=0.5)
    with pytest.raises(ValueError, match="start_pose_distance"):
        EnvConfig(start_pose_distance=(3.0, 1.0))
