"""The 40-value observation (agileflight/envs/observation.py) at a tilted, turned attitude,
checked against a rotation matrix built by hand from roll, pitch and yaw:

- values 0..5 are the first two columns of R_WB (world directions of the body x and y axes);
- values 9..11 are omega in the body frame, the frame in which the simulator integrates it:
  a drone spinning about the world z axis reports R^T (0, 0, w), and holding that body rate
  for one control step turns its attitude about world z by w dt;
- velocity and the gate vectors stay in the world frame whatever the attitude.
"""
import math

import numpy as np
import pytest
import torch

from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.sim.dynamics import rotation_matrix
from agileflight.tracks.track import Track

ROLL, PITCH, YAW = -0.7, 0.4, 2.2


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def hamilton(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def attitude():
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll), and the same rotation as a quaternion [w, x, y, z]."""
    R = rot_z(YAW) @ rot_y(PITCH) @ rot_x(ROLL)
    qz = [math.cos(YAW / 2), 0, 0, math.sin(YAW / 2)]
    qy = [math.cos(PITCH / 2), 0, math.sin(PITCH / 2), 0]
    qx = [math.cos(ROLL / 2), math.sin(ROLL / 2), 0, 0]
    return R, hamilton(hamilton(qz, qy), qx)


def track():
    return Track("line", positions=[[0.0, 0, 3], [10.0, 0, 3]], yaws=[0.0, math.pi], gate_size=1.5,
                 bounds=[-20, -20, 0, 30, 20, 10], start_position=[-4.0, 1.0, 3.5], start_yaw=0.0)


def tilted_env(omega_body, vel=(1.5, -0.5, 0.25)):
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0)), [track()])
    env.reset(training=False)
    R, q = attitude()
    s = env.sim.state
    s.quat[0] = torch.tensor(q, dtype=torch.float32)
    s.omega[0] = torch.tensor(omega_body, dtype=torch.float32)
    s.vel[0] = torch.tensor(vel, dtype=torch.float32)
    return env, R


def test_the_hand_quaternion_is_the_hand_matrix():
    R, q = attitude()
    w, x, y, z = q
    # the textbook R(q), written out, against the product of the three elementary rotations
    Rq = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                   [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                   [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    assert np.allclose(R, Rq, atol=1e-12)
    assert abs(R[2, 0]) > 0.3 and abs(R[2, 1]) > 0.3  # tilted: no column lies in the ground plane


def test_rotation_columns_at_a_tilted_attitude():
    env, R = tilted_env((0.0, 0.0, 0.0))
    obs = env._observe()[0].double().numpy()
    assert np.allclose(obs[0:3], R[:, 0], atol=1e-6)  # body x in the world
    assert np.allclose(obs[3:6], R[:, 1], atol=1e-6)  # body y in the world
    # not the rows (R transposed): they differ at this attitude
    assert not np.allclose(obs[0:3], R[0, :], atol=1e-2)


def test_omega_is_in_the_body_frame_and_velocity_and_gates_in_the_world_frame():
    w_world = np.array([0.0, 0.0, 2.0])  # a spin about the world vertical
    R, _ = attitude()
    w_body = R.T @ w_world
    env, _ = tilted_env(w_body)
    obs = env._observe()[0].double().numpy()
    assert np.allclose(obs[9:12], w_body, atol=1e-6)
    assert not np.allclose(obs[9:12], w_world, atol=0.1)
    assert np.allclose(obs[6:9], [1.5, -0.5, 0.25], atol=1e-6)
    # the drone-to-corner vectors of gate 0 do not turn with the drone: top-left corner of
    # gate 0 (0, 0.75, 3.75) seen from (-4, 1, 3.5)
    assert np.allclose(obs[16:19], [4.0, -0.25, 0.25], atol=1e-5)


def test_holding_a_body_rate_turns_the_attitude_about_the_world_axis_it_names():
    """Command exactly the body rates the drone has: rotation about a fixed axis, the world z."""
    w = 2.0
    R, _ = attitude()
    w_body = R.T @ np.array([0.0, 0.0, w])
    env, _ = tilted_env(w_body, vel=(0.0, 0.0, 0.0))
    p = env.sim.params
    a = torch.zeros(1, 4)
    a[0, 0] = env.hover_action[0]
    a[0, 1:] = torch.tensor(w_body, dtype=torch.float32) / p.max_rates
    obs, *_ = env.step(a)
    turned = rot_z(w * env.dt) @ R
    o = obs[0].double().numpy()
    assert np.allclose(o[0:3], turned[:, 0], atol=2e-3) and np.allclose(o[3:6], turned[:, 1], atol=2e-3)
    assert not np.allclose(o[0:3], R[:, 0], atol=2e-2)  # it did turn, by 0.04 rad
    assert np.allclose(o[9:12], w_body, atol=5e-2)  # and kept its body rates (motor lag: a few per cent)
    assert np.allclose(o[12:16], a[0].numpy(), atol=1e-6)  # the previous action


# ---------------------------------------------------------------- observation_frame: body

def body_env(scene_yaw=0.0, vel=(1.5, -0.5, 0.25)):
    """The scene of tilted_env (track, drone pose, velocity) turned as a whole by scene_yaw about
    the world vertical through the origin, with the body-frame observation."""
    Rs = rot_z(scene_yaw)
    t = track()
    turned = Track("line", positions=(Rs @ np.asarray(t.positions).T).T, yaws=np.asarray(t.yaws) + scene_yaw,
                   gate_size=1.5, bounds=[-30, -30, 0, 30, 30, 10],
                   start_position=Rs @ np.asarray(t.start_position), start_yaw=scene_yaw)
    env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0), observation_frame="body"), [turned])
    env.reset(training=False)
    R, _ = attitude()
    R = Rs @ R
    s = env.sim.state
    s.pos[0] = torch.tensor(Rs @ np.array([-4.0, 1.0, 3.5]), dtype=torch.float32)
    s.quat[0] = torch.tensor(_quat_of(R), dtype=torch.float32)
    s.vel[0] = torch.tensor(Rs @ np.asarray(vel), dtype=torch.float32)
    s.omega[0] = torch.tensor([0.3, -0.2, 0.5], dtype=torch.float32)
    return env, R


def _quat_of(R):
    from scipy.spatial.transform import Rotation
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return [w, x, y, z]


def test_body_frame_values_by_hand():
    env, R = body_env()
    o = env._observe()[0].double().numpy()
    assert o.shape == (40,)
    assert np.allclose(o[0:3], R.T @ [0, 0, 1], atol=1e-5)  # the world's up, seen from the drone
    assert np.allclose(o[3:6], R.T @ [1, 0, 0], atol=1e-5)  # gate 0 is passed along world +x
    assert np.allclose(o[6:9], R.T @ [1.5, -0.5, 0.25], atol=1e-5)
    assert np.allclose(o[9:12], [0.3, -0.2, 0.5], atol=1e-6)  # omega was in the body frame already
    # top-left corner of gate 0 (0, 0.75, 3.75) seen from (-4, 1, 3.5), then turned into the body
    assert np.allclose(o[16:19], R.T @ [4.0, -0.25, 0.25], atol=1e-5)
    # top-left of gate 1 (passed along -x: its left is world -y) minus top-left of gate 0
    assert np.allclose(o[28:31], R.T @ [10.0, -1.5, 0.0], atol=1e-5)


def test_body_frame_is_the_same_however_the_scene_is_turned_and_world_frame_is_not():
    env = body_env(0.0)[0]
    a = env._observe()[0]
    env.cfg.observation_frame = "world"
    a_world = env._observe()[0]
    for yaw in (0.9, 2.5, -2.0):
        env, _ = body_env(yaw)
        assert torch.allclose(env._observe()[0], a, atol=2e-5)
        env.cfg.observation_frame = "world"
        assert not torch.allclose(env._observe()[0], a_world, atol=0.1)


def test_body_frame_is_for_the_state_observation():
    with pytest.raises(ValueError, match="observation_frame"):
        EnvConfig(observation_frame="body", observation="vision")
    with pytest.raises(ValueError, match="observation_frame"):
        EnvConfig(observation_frame="yaw")


def test_a_gate_beyond_the_distance_cap_is_observed_at_the_cap_with_its_shape():
    # gate 0's centre is (4, -1, -0.5) from the drone (4.15 m), gate 1's is 10 m beyond gate 0's
    env = tilted_env((0.0, 0.0, 0.0))[0]
    free = env._observe()[0].double().numpy()
    env.cfg.gate_distance_cap = 5.0  # gate 0 inside, gate 1 beyond: only the second block changes
    o = env._observe()[0].double().numpy()
    assert np.allclose(o[:28], free[:28], atol=1e-6)
    assert np.allclose(o[28:31], [5.0, -1.5, 0.0], atol=1e-5)  # top-left to top-left, centres 5 m apart
    assert np.allclose(o[34:37], [5.0, 1.5, 0.0], atol=1e-5)  # bottom-right: (0, -.75, 2.25) to (10, .75, 2.25)
    env.cfg.gate_distance_cap = 3.0  # now gate 0 too: its centre at 3 m in the same direction
    o = env._observe()[0].double().numpy()
    centre = np.array([4.0, -1.0, -0.5]) * 3.0 / math.sqrt(17.25)
    assert np.allclose(o[16:19], centre + [0.0, 0.75, 0.75], atol=1e-5)  # top-left: left is +y, up is +z
    assert np.allclose(o[22:25], centre + [0.0, -0.75, -0.75], atol=1e-5)  # bottom-right
    assert np.allclose(o[28:31], [3.0, -1.5, 0.0], atol=1e-5)
    env.cfg.observation_frame = "body"  # the body frame turns the capped vectors, nothing else
    R = tilted_env((0.0, 0.0, 0.0))[1]
    assert np.allclose(env._observe()[0].double().numpy()[16:19], R.T @ (centre + [0.0, 0.75, 0.75]), atol=1e-5)
    with pytest.raises(ValueError, match="gate_distance_cap"):
        EnvConfig(gate_distance_cap=-1.0)


def test_a_third_gate_observed_adds_its_corners_from_the_second():
    # three gates in a row along +x, 10 m apart, the third one a metre higher
    t = Track("row", positions=[[0.0, 0, 3], [10.0, 0, 3], [20.0, 0, 4]], yaws=[0.0, 0.0, 0.0], gate_size=1.5,
              bounds=[-20, -20, 0, 30, 20, 10], start_position=[-4.0, 1.0, 3.5], start_yaw=0.0)
    envs = {}
    for gates in (2, 3):
        for frame in ("world", "body"):
            env = RacingEnv(EnvConfig(start_jitter=(0, 0, 0), gates_observed=gates, observation_frame=frame), [t])
            env.reset(training=False)
            envs[gates, frame] = env
    for frame in ("world", "body"):
        two, three = envs[2, frame]._observe()[0], envs[3, frame]._observe()[0]
        assert two.shape == (40,) and three.shape == (52,) and envs[3, frame].obs_dim == 52
        assert torch.allclose(three[:40], two, atol=1e-6)  # the paper's 40 values come first, unchanged
    R = rotation_matrix(envs[3, "body"].sim.state.quat)[0].numpy()
    third_world = envs[3, "world"]._observe()[0].double().numpy()[40:].reshape(4, 3)
    assert np.allclose(third_world, [[10.0, 0.0, 1.0]] * 4, atol=1e-5)  # every corner: the same shift
    third_body = envs[3, "body"]._observe()[0].double().numpy()[40:].reshape(4, 3)
    assert np.allclose(third_body, third_world @ R, atol=1e-5)
    env = envs[3, "world"]
    env.cfg.gate_distance_cap = 5.0  # each gate capped from the one before it: the third at 5 m from the second
    assert np.allclose(env._observe()[0].double().numpy()[40:43], np.array([10.0, 0.0, 1.0]) * 5 / math.sqrt(101),
                       atol=1e-5)
    env.next_gate[0] = 2  # past the last gate the observation wraps round to gate 0, then gate 1
    o = env._observe()[0].double().numpy()
    assert np.allclose(o[28:31], [-5.0 * 20 / math.sqrt(401), 0.0, -5.0 / math.sqrt(401)], atol=1e-5)
    assert np.allclose(o[40:43], [5.0, 0.0, 0.0], atol=1e-5)
    with pytest.raises(ValueError, match="gates_observed"):
        EnvConfig(gates_observed=0)
