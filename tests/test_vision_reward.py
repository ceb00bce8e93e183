"""The VB reward column: each term by hand, the weights of the paper's table, and the env's wiring."""
import math

import pytest
import torch

from agileflight.config import ConfigError, from_dict
from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.envs.reward import SB_WEIGHTS, RewardConfig, StepOutcome
from agileflight.envs.vision_reward import view_quality, vision_reward_terms
from agileflight.tracks.track import Track


def pitch(deg: float) -> list[float]:
    """[w, x, y, z] of a rotation about the body y axis: positive pitches the nose down (FLU)."""
    h = math.radians(deg) / 2
    return [math.cos(h), 0.0, math.sin(h), 0.0]


def yaw(deg: float) -> list[float]:
    h = math.radians(deg) / 2
    return [math.cos(h), 0.0, 0.0, math.sin(h)]


def test_the_vb_column_of_the_table_in_order():
    cfg = RewardConfig(kind="vision")
    order = ("progress", "gate_pass", "error", "crash", "body_rate", "diff_thrust", "diff_xy", "diff_z", "linear")
    assert [getattr(cfg, k) for k in order] == [0.8, 4.0, -1.0, -4.0, -0.01, -0.05, -0.01, -0.01, 0.01]
    # the default is the SB column, unchanged
    assert [getattr(RewardConfig(), k) for k in order] == [1.0, 1.0, 0.0, -4.0, -0.001, -0.0001, -0.0002, -0.0002, 0.01]
    assert {k: getattr(RewardConfig(), k) for k in SB_WEIGHTS} == SB_WEIGHTS
    # a weight given explicitly wins over the column; an unknown kind is an error naming the field
    assert from_dict(RewardConfig, {"kind": "vision", "gate_pass": 2.0}).gate_pass == 2.0
    with pytest.raises(ConfigError, match="kind"):
        from_dict(RewardConfig, {"kind": "pixels"})


def test_view_quality_by_hand():
    quat = torch.tensor([[1.0, 0, 0, 0], pitch(30.0), yaw(60.0), yaw(180.0), [1.0, 0, 0, 0]])
    gate_yaw = torch.tensor([0.0, 0.0, 0.0, 0.0, math.pi / 2])
    rho = view_quality(quat, gate_yaw, tilt_deg=30.0)
    # level: the axis is 30 deg above the horizontal gate normal; pitched 30 deg down it is on it
    assert rho[0].item() == pytest.approx(math.cos(math.radians(30)), abs=1e-6)
    assert rho[1].item() == pytest.approx(1.0, abs=1e-6)
    # yawed 60 deg off the normal: cos 60 cos 30; facing away: clipped at 0; gate turned 90 deg: 0
    assert rho[2].item() == pytest.approx(0.5 * math.cos(math.radians(30)), abs=1e-6)
    assert rho[3].item() == 0.0
    assert rho[4].item() == pytest.approx(0.0, abs=1e-6)
    assert view_quality(quat[:1], gate_yaw[:1], tilt_deg=0.0).item() == pytest.approx(1.0, abs=1e-6)


def terms(rho=0.5, **kw):
    base = dict(dist_before=torch.tensor([5.0]), dist_after=torch.tensor([4.5]),
                passed=torch.tensor([False]), error=torch.tensor([0.0]), crashed=torch.tensor([False]),
                omega=torch.zeros(1, 3), max_rates=torch.tensor([4.0, 4.0, 2.0]),
                action=torch.zeros(1, 4), action_filtered=torch.zeros(1, 4))
    base.update(kw)
    return vision_reward_terms(RewardConfig(kind="vision"), StepOutcome(**base), torch.as_tensor(rho).reshape(1))


def test_vb_progress_pays_approach_times_rho_and_charges_retreat_in_full():
    assert terms()["progress"].item() == pytest.approx(0.8 * 0.5 * 0.5)
    assert terms(rho=torch.tensor([0.0]))["progress"].item() == 0.0
    # moving 0.3 m away costs 0.8 * 0.3 whatever the camera sees
    away = terms(dist_after=torch.tensor([5.3]), rho=torch.tensor([0.25]))["progress"].item()
    assert away == pytest.approx(-0.8 * 0.3, rel=1e-5)


def test_vb_gate_pass_is_four_minus_the_error_in_metres():
    assert terms(passed=torch.tensor([True]), error=torch.tensor([0.3]))["gate_pass"].item() == pytest.approx(3.7)
    assert terms(passed=torch.tensor([True]), error=torch.tensor([0.0]))["gate_pass"].item() == 4.0
    assert terms(passed=torch.tensor([False]), error=torch.tensor([0.3]))["gate_pass"].item() == 0.0


def test_vb_penalties_by_hand():
    t = terms(crashed=torch.tensor([True]), omega=torch.tensor([[2.0, -1.0, 5.0]]),
              action=torch.tensor([[0.2, -0.1, 0.1, 0.4]]))
    assert t["crash"].item() == -4.0
    assert t["body_rate"].item() == pytest.approx(-0.01 * (0.25 + 0.0625))  # yaw rate not penalized
    cmd = lambda d: 0.01 * abs(d) + d * d  # noqa: E731
    expected = -0.05 * cmd(0.2) - 0.01 * (cmd(-0.1) + cmd(0.1)) - 0.01 * cmd(0.4)
    assert t["command"].item() == pytest.approx(expected, rel=1e-5)
    assert set(t) == {"progress", "gate_pass", "crash", "body_rate", "command"}


def line_track():
    return Track("line", positions=[[0.0, 0, 3], [10.0, 0, 3]], yaws=[0.0, math.pi], gate_size=1.5,
                 bounds=[-20, -20, 0, 30, 20, 10], start_position=[-3.0, 0, 3], start_yaw=0.0)


def test_the_env_weights_its_progress_by_the_view_of_the_gate_next_before_the_step():
    """The same flight under both columns: the VB progress is 0.8 rho times the SB one while
    approaching, rho from the drone's attitude against gate 0's normal."""
    envs = {k: RacingEnv(EnvConfig(start_jitter=(0, 0, 0), reward=RewardConfig(kind=k)), [line_track()] * 2)
            for k in ("state", "vision")}
    for env in envs.values():
        env.reset(training=False)
        env.sim.state.vel[:] = torch.tensor([3.0, 0.0, 0.0])  # flying at gate 0
        env.sim.state.quat[1] = torch.tensor(yaw(40.0))  # slot 1 looks 40 deg off it
    a = torch.zeros(2, 4)
    a[:, 0] = envs["state"].hover_action
    got = {k: env.step(a)[4]["terms"] for k, env in envs.items()}
    quat = envs["vision"].sim.state.quat
    rho = view_quality(quat, torch.zeros(2), 30.0)
    assert rho[1] < rho[0] - 0.1
    assert bool((got["state"]["progress"] > 0).all())
    assert torch.allclose(got["vision"]["progress"], 0.8 * rho * got["state"]["progress"], rtol=1e-5, atol=1e-7)
    # the passes and penalties of the state column are reward_terms' own (SB weights)
    st = envs["state"]
    assert got["state"]["body_rate"].tolist() == pytest.approx(
        (-0.001 * ((st.sim.state.omega[:, :2] / st.sim.params.max_rates[:2]) ** 2).sum(-1)).tolist(), abs=1e-9)


def test_in_view_by_hand():
    """A 90-degree, 84 x 84 camera: half fields of view of 45 degrees across and up. A level
    drone at the origin looking along +x; in the vertical plane through the axis the tilt adds
    to the elevation, off it the frustum is not a cone, so azimuths are checked untilted."""
    from agileflight.render.camera import CameraConfig, in_view

    def d(az, el):
        a, e = math.radians(az), math.radians(el)
        return [5 * math.cos(e) * math.cos(a), 5 * math.cos(e) * math.sin(a), 5 * math.sin(e)]

    def seen(cam, *points):
        n = len(points)
        return in_view(cam, torch.zeros(n, 3), torch.tensor([[1.0, 0, 0, 0]] * n), torch.tensor(points)).tolist()

    flat, tilted = CameraConfig(hfov_deg=90.0, tilt_deg=0.0), CameraConfig(hfov_deg=90.0, tilt_deg=30.0)
    # 40 deg aside: in, 50: out; 44 deg up: in, 46: out; behind: out
    assert seen(flat, d(0, 0), d(40, 0), d(-50, 0), d(0, 44), d(0, -46), d(180, 0)) == [True, True, False, True, False, False]
    # tilted 30 deg up: 74 deg up is 44 above the axis (in), -16 is 46 below (out), -14 is 44 below (in)
    assert seen(tilted, d(0, 30), d(0, 74), d(0, -16), d(0, -14)) == [True, True, False, True]
    # the drone yawed 90 degrees left sees the point at azimuth 90 straight ahead
    assert in_view(flat, torch.zeros(1, 3), torch.tensor([yaw(90.0)]), torch.tensor([d(90, 0)])).item()


def test_the_view_penalty_charges_each_step_the_next_gate_is_out_of_the_image():
    with pytest.raises(ConfigError, match="view"):
        RewardConfig(view=0.1)
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0), reward=RewardConfig(view=-0.1)), [line_track()] * 2)
    env.reset(training=False)
    env.sim.state.quat[1] = torch.tensor(yaw(120.0))  # slot 1 looks away from gate 0
    a = torch.zeros(2, 4)
    a[:, 0] = env.hover_action
    terms = env.step(a)[4]["terms"]
    assert terms["view"].tolist() == pytest.approx([0.0, -0.1])
    # off by default: no such term
    plain = RacingEnv(EnvConfig(start_jitter=(0, 0, 0)), [line_track()])
    plain.reset(training=False)
    assert "view" not in plain.step(a[:1])[4]["terms"]
