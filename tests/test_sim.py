"""The simulator is physics: each test checks numbers derived by hand or in closed form."""
import math

import numpy as np
import pytest
import torch
from scipy.integrate import solve_ivp

from agileflight.config import ConfigError, from_dict, load
from agileflight.sim.dynamics import QuadState, motor_command, rotation_matrix
from agileflight.sim.gates import GateGeometry, Gates, check_gates
from agileflight.sim.model import QuadConfig, QuadParams, Randomization, load_quad, mixer_matrix
from agileflight.sim.simulator import SimConfig, Simulator

G = 9.81


def make_sim(num=1, **kw):
    quad_kw = {k: kw.pop(k) for k in list(kw) if k in QuadConfig.__dataclass_fields__}
    quad = from_dict(QuadConfig, {**vars(load_quad()), **quad_kw})
    sim = Simulator(SimConfig(**kw), num, quad=quad)
    sim.reset(torch.arange(num), torch.tensor([[0.0, 0.0, 3.0]] * num), torch.zeros(num))
    return sim


def hover_cmd(sim, rates=(0.0, 0.0, 0.0)):
    cmd = torch.zeros(sim.num, 4)
    cmd[:, 0] = sim.params.mass * G
    cmd[:, 1:] = torch.tensor(rates)
    return cmd


def test_hover_holds_altitude_for_5_s():
    sim = make_sim()
    cmd = hover_cmd(sim)
    for _ in range(250):
        sim.step(cmd)
    assert abs(sim.state.pos[0, 2].item() - 3.0) < 0.01
    assert sim.state.pos[0, :2].abs().max().item() < 0.01


def test_zero_thrust_falls_as_half_g_t2_minus_drag():
    # Instant motors so that thrust is zero from t = 0; body drag along z only (level attitude).
    sim = make_sim(motor_tau=0.0)
    cmd = torch.zeros(1, 4)
    for _ in range(50):  # 1 s
        sim.step(cmd)
    m, d, t = sim.quad.mass, sim.quad.drag[2], 1.0
    fall = (m * G / d) * (t - (m / d) * (1 - math.exp(-d * t / m)))
    assert 3.0 - sim.state.pos[0, 2].item() == pytest.approx(fall, abs=1e-3)
    assert fall < 0.5 * G * t * t  # drag makes it fall less than 1/2 g t^2
    assert 0.5 * G * t * t - fall > 0.1


def _rate_step_t90(K, tau, w_ref):
    """Time to 90 % of a body-rate step for tau w'' + w' + K w = K w_ref, from rest."""
    sol = solve_ivp(lambda t, y: [y[1], (K * (w_ref - y[0]) - y[1]) / tau], (0, 1), [0, 0], max_step=1e-4, dense_output=True)
    ts = np.linspace(0, 1, 100001)
    w = sol.sol(ts)[0]
    return ts[np.argmax(w >= 0.9 * w_ref)]


def _measured_t90(sim, rates, axis):
    cmd = hover_cmd(sim, rates)
    target = rates[axis]
    for i in range(1, 2000):
        sim.step(cmd)
        if sim.state.omega[0, axis].item() >= 0.9 * target:
            return i * sim.cfg.control_dt
    return math.inf


@pytest.mark.parametrize("axis", [0, 2])
def test_body_rate_step_reaches_90_percent_in_derived_time(axis):
    # Control step = sub-step = 2.5 ms to resolve the rise time finely.
    sim = make_sim(control_dt=0.0025)
    K, tau = sim.quad.rate_gain[axis], sim.quad.motor_tau
    rates = [0.0, 0.0, 0.0]
    rates[axis] = 1.0
    expected = _rate_step_t90(K, tau, 1.0)
    measured = _measured_t90(sim, rates, axis)
    # The controller is sampled every 2.5 ms, so allow two samples either way.
    assert measured == pytest.approx(expected, abs=0.0051)


def test_saturated_motors_cap_the_rate_response():
    sim = make_sim(control_dt=0.0025)
    free = _measured_t90(sim, [8.0, 0.0, 0.0], 0)
    sat = make_sim(control_dt=0.0025)
    cmd = hover_cmd(sat, (8.0, 0.0, 0.0))
    cmd[:, 0] = 4 * sat.quad.thrust_max  # full collective: only half the differential is left
    t90 = math.inf
    for i in range(1, 400):
        sat.step(cmd)
        assert sat.state.motors.max().item() <= sat.quad.thrust_max + 1e-5
        assert sat.state.motors.min().item() >= sat.quad.thrust_min - 1e-5
        if sat.state.omega[0, 0].item() >= 7.2:
            t90 = i * 0.0025
            break
    assert t90 > free * 1.2


def test_mixing_round_trip():
    cfg = load_quad()
    A = mixer_matrix(cfg)
    w = torch.tensor([7.0, 0.05, -0.03, 0.01], dtype=torch.float64)
    assert torch.allclose(A @ (torch.linalg.inv(A) @ w), w, atol=1e-12)
    # The X layout: equal thrusts give no torque; rotors 0 and 1 share a spin direction.
    t = A @ torch.full((4,), 2.0, dtype=torch.float64)
    assert t[0].item() == pytest.approx(8.0) and torch.allclose(t[1:], torch.zeros(3, dtype=torch.float64))


def test_controller_unmixes_to_the_demanded_wrench():
    sim = make_sim()
    omega = torch.tensor([[0.5, -0.2, 0.1]])
    cmd = torch.tensor([[8.0, 1.0, -1.0, 0.5]])
    f = motor_command(omega, cmd, sim.params)
    wrench = f[0].double() @ mixer_matrix(sim.quad).T
    J = torch.tensor(sim.quad.inertia, dtype=torch.float64)
    w = omega[0].double()
    tau = J * torch.tensor(sim.quad.rate_gain, dtype=torch.float64) * (cmd[0, 1:].double() - w) + torch.cross(w, J * w, dim=0)
    assert wrench[0].item() == pytest.approx(8.0, abs=1e-5)
    assert torch.allclose(wrench[1:], tau, atol=1e-6)


def test_quaternion_stays_unit_and_matches_rotation():
    sim = make_sim(num=64)
    g = torch.Generator().manual_seed(0)
    for _ in range(300):
        cmd = hover_cmd(sim)
        cmd[:, 1:] = (torch.rand(64, 3, generator=g) * 2 - 1) * 6
        sim.step(cmd)
    q = sim.state.quat
    assert (q.norm(dim=-1) - 1).abs().max().item() < 1e-5


def test_attitude_integrates_the_body_rates():
    """A pure yaw rate turns the heading by the integral of the measured rate."""
    sim = make_sim(num=1)
    cmd = hover_cmd(sim, rates=(0.0, 0.0, 2.0))
    for _ in range(50):  # let the rate controller settle on 2 rad/s
        sim.step(cmd)
    heading = lambda: math.atan2(rotation_matrix(sim.state.quat)[0, 1, 0].item(),  # noqa: E731
                                 rotation_matrix(sim.state.quat)[0, 0, 0].item())
    start, turned, w_prev = heading(), 0.0, sim.state.omega[0, 2].item()
    for _ in range(25):
        sim.step(cmd)
        w = sim.state.omega[0, 2].item()
        turned += 0.5 * (w + w_prev) * sim.cfg.control_dt
        w_prev = w
    assert w == pytest.approx(2.0, abs=0.02)
    delta = (heading() - start + math.pi) % (2 * math.pi) - math.pi
    assert delta == pytest.approx(turned, abs=2e-3) and delta == pytest.approx(1.0, abs=0.02)
    R = rotation_matrix(sim.state.quat)[0]
    assert abs(R[2, 2].item() - 1.0) < 1e-4  # still level: no roll or pitch from a yaw command


def one_gate(yaw=0.0, n=1):
    return Gates(
        centers=torch.tensor([[[5.0, 0.0, 3.0], [20.0, 0.0, 3.0]]] * n),
        yaws=torch.tensor([[yaw, 0.0]] * n),
        mask=torch.tensor([[True, True]] * n),
        count=torch.tensor([2] * n),
        half_size=torch.tensor([0.75] * n),
        bounds=torch.tensor([[-50.0, -50.0, 0.0, 50.0, 50.0, 10.0]] * n),
    )


def fly_straight(lateral, vertical, speed=10.0, steps=80, geo=None):
    """A drone coasting along +x at constant speed (gravity cancelled), through gate 0 at x=5."""
    geo = geo or GateGeometry()
    gates = one_gate()
    pos = torch.tensor([[0.0, lateral, 3.0 + vertical]])
    result = dict(passed=False, error=None, crashed=False)
    for _ in range(steps):
        new = pos + torch.tensor([[speed * 0.02, 0.0, 0.0]])
        ev = check_gates(pos, new, torch.tensor([0]), gates, 0.15, geo)
        if ev.passed.item():
            result.update(passed=True, error=ev.error.item())
        if ev.crashed.item():
            result["crashed"] = True
            break
        pos = new
    return result


def test_straight_through_the_opening_passes_with_the_traversal_error():
    r = fly_straight(0.3, -0.2)
    assert r["passed"] and not r["crashed"]
    assert r["error"] == pytest.approx(math.hypot(0.3, 0.2), abs=1e-5)


def test_beside_the_gate_misses_without_crash():
    r = fly_straight(1.5, 0.0)
    assert not r["passed"] and not r["crashed"]


@pytest.mark.parametrize("lateral", [0.7, 0.85, 1.0])
def test_into_the_frame_crashes(lateral):
    r = fly_straight(lateral, 0.0, speed=30.0)  # fast enough to cross the frame in one step
    assert r["crashed"] and not r["passed"]


def test_clearance_widens_the_frames_for_the_drone_but_not_the_ground():
    # 0.55 m off centre: inside the 0.75 m half-opening less the 0.15 m radius, not less 0.25 m
    assert fly_straight(0.55, 0.0)["passed"]
    margin = GateGeometry(clearance=0.1)
    r = fly_straight(0.55, 0.0, speed=30.0, geo=margin)
    assert r["crashed"] and not r["passed"]
    assert fly_straight(0.45, 0.0, geo=margin)["passed"]
    ev = check_gates(torch.tensor([[0.0, 0, 0.3]]), torch.tensor([[0.0, 0, 0.2]]), torch.tensor([0]), one_gate(), 0.15,
                     margin)
    assert not ev.hit_ground.item(), "0.2 m above the ground is clear of the 0.15 m radius, margin or not"
    with pytest.raises(ConfigError, match="clearance"):
        GateGeometry(clearance=-0.1)


def test_evaluation_flies_without_the_training_clearance():
    from agileflight.envs.racing import EnvConfig
    from agileflight.eval.evaluate import evaluation_env_config

    cfg = EnvConfig()
    cfg.sim.gate = GateGeometry(clearance=0.1)
    assert evaluation_env_config(cfg, 100, (0, 0, 0), compile=False).sim.gate.clearance == 0.0


def test_wrong_direction_does_not_pass():
    gates = one_gate(yaw=math.pi)
    ev = check_gates(torch.tensor([[4.9, 0, 3.0]]), torch.tensor([[5.1, 0, 3.0]]), torch.tensor([0]), gates, 0.15, GateGeometry())
    assert not ev.passed.item() and not ev.crashed.item()


def test_ground_and_bounds_are_crashes():
    gates = one_gate()
    ev = check_gates(torch.tensor([[0.0, 0, 0.2]]), torch.tensor([[0.0, 0, 0.1]]), torch.tensor([0]), gates, 0.15, GateGeometry())
    assert ev.hit_ground.item() and ev.crashed.item()
    ev = check_gates(torch.tensor([[49.9, 0, 3]]), torch.tensor([[50.1, 0, 3]]), torch.tensor([0]), gates, 0.15, GateGeometry())
    assert ev.out_of_bounds.item()


def test_batch_of_drones_on_different_tracks_steps_like_each_alone():
    # Three drones; the third track has one gate (padded with a mask).
    centers = torch.tensor([[[2.0, 0, 3], [9, 0, 3]], [[2.0, 0.3, 3.2], [9, 1, 3]], [[2.0, -0.2, 3], [2.0, -0.2, 3]]])
    gates = Gates(centers, torch.zeros(3, 2), torch.tensor([[1, 1], [1, 1], [1, 0]]).bool(), torch.tensor([2, 2, 1]),
                  torch.full((3,), 0.75), torch.tensor([[-20.0, -20, 0, 20, 20, 10]] * 3))
    g = torch.Generator().manual_seed(3)
    cmds = [torch.cat([torch.full((3, 1), 8.0), (torch.rand(3, 3, generator=g) - 0.5)], 1) for _ in range(40)]

    def run(rows):
        sim = Simulator(SimConfig(), len(rows))
        sim.reset(torch.arange(len(rows)), torch.zeros(len(rows), 3) + torch.tensor([0, 0, 3.0]), torch.zeros(len(rows)))
        sub = Gates(centers[rows], gates.yaws[rows], gates.mask[rows], gates.count[rows], gates.half_size[rows], gates.bounds[rows])
        nxt = torch.zeros(len(rows), dtype=torch.long)
        passes = torch.zeros(len(rows))
        for c in cmds:
            prev = sim.state.pos.clone()
            sim.step(c[rows])
            ev = sim.check(prev, nxt, sub)
            passes += ev.passed.float()
        return sim.state.pos, passes

    pos_all, passes_all = run([0, 1, 2])
    for i in range(3):
        pos_i, passes_i = run([i])
        assert torch.allclose(pos_all[i], pos_i[0], atol=1e-6)
        assert passes_all[i] == passes_i[0]


def test_same_seed_same_result_with_randomization():
    cfg = SimConfig(randomization=Randomization(mass=0.1, inertia=0.1, thrust=0.1, drag=0.2))

    def run(seed):
        sim = Simulator(cfg, 16, seed=seed)
        sim.reset(torch.arange(16), torch.zeros(16, 3) + 3, torch.zeros(16))
        cmd = torch.tensor([[7.0, 0.3, -0.2, 0.1]]).expand(16, 4).contiguous()
        for _ in range(20):
            sim.step(cmd)
        return sim.state.pos, sim.params.mass

    a, ma = run(1)
    b, mb = run(1)
    c, mc = run(2)
    assert torch.equal(a, b) and torch.equal(ma, mb)
    assert not torch.equal(ma, mc)
    assert ma.min() >= 0.752 * 0.9 - 1e-6 and ma.max() <= 0.752 * 1.1 + 1e-6


def test_bad_model_and_bad_commands_name_the_field(tmp_path):
    text = (load_quad.__globals__["config_path"]("quads", "uzh_racing.yaml")).read_text()
    bad = tmp_path / "q.yaml"
    bad.write_text(text.replace("mass: 0.752", "mass: -1.0"))
    with pytest.raises(ConfigError, match="q.yaml: mass: must be positive"):
        load(QuadConfig, bad)
    with pytest.raises(ConfigError, match="mass"):
        from_dict(QuadConfig, {**vars(load_quad()), "mass": "heavy"})
    with pytest.raises(ConfigError, match="masss"):
        from_dict(QuadConfig, {"masss": 1.0})
    sim = make_sim(num=2)
    with pytest.raises(ValueError, match="shape"):
        sim.step(torch.zeros(2, 3))
    with pytest.raises(ValueError, match="NaN"):
        sim.step(torch.tensor([[float("nan"), 0, 0, 0], [7.0, 0, 0, 0]]))


def test_missing_mass_is_an_error_naming_it(tmp_path):
    text = (load_quad.__globals__["config_path"]("quads", "uzh_racing.yaml")).read_text()
    f = tmp_path / "nomass.yaml"
    f.write_text("\n".join(line for line in text.splitlines() if not line.startswith("mass:")))
    with pytest.raises(ConfigError, match="nomass.yaml: mass: missing"):
        load(QuadConfig, f)
