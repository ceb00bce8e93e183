"""Export for onboard inference: the exported policy acts as the checkpoint does; the layout JSON is right."""
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from agileflight.envs.observation import OBS_DIM
from agileflight.envs.racing import RacingEnv
from agileflight.eval.evaluate import evaluation_env_config, load_policy
from agileflight.export.bundle import export_policy
from agileflight.export.formats import eager_runner, load_onnx, load_torchscript
from agileflight.export.layout import observation_entries
from agileflight.export.policy import DeployedPolicy
from agileflight.tracks.library import resolve_tracks

CKPT = Path(__file__).resolve().parents[1] / "models" / "st_splits" / "model.pt"


@pytest.fixture(scope="module")
def policy():
    torch.set_num_threads(1)
    return load_policy(str(CKPT))


@pytest.fixture(scope="module")
def recorded(policy):
    """Observations of a few jittered flights of the policy, and the env actions it chose."""
    cfg = evaluation_env_config(policy.env_cfg, 40, (0.8, 0.8, 0.6), compile=False)
    env = RacingEnv(cfg, resolve_tracks(["splits", "figure8"]) * 2, seed=3)
    obs, rows, acts = env.reset(training=False), [], []
    for _ in range(40):
        a, _ = policy.ppo.act(obs, deterministic=True)
        rows.append(obs.clone())
        acts.append(a.clamp(-1.0, 1.0))  # what RacingEnv.step applies
        obs, *_ = env.step(a)
    return torch.cat(rows).numpy(), torch.cat(acts).numpy()


@pytest.fixture(scope="module")
def exported(policy, tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    return {fmt: export_policy(policy, fmt, d / f"policy.{ext}") for fmt, ext in (("onnx", "onnx"), ("torchscript", "ts"))}


def test_recorded_actions_are_varied(recorded):
    obs, act = recorded
    assert obs.shape == (160, 40) and act.shape == (160, 4)
    assert np.ptp(act, axis=0).min() > 0.05  # a constant policy would pass the comparisons below too


def test_eager_module_matches_the_checkpoint(policy, recorded):
    obs, act = recorded
    np.testing.assert_allclose(eager_runner(DeployedPolicy.from_ppo(policy.ppo))(obs), act, atol=1e-5, rtol=0)


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_exported_actions_match_the_checkpoint(fmt, exported, recorded):
    obs, act = recorded
    model, _ = exported[fmt]
    run = load_onnx(model) if fmt == "onnx" else load_torchscript(model)
    np.testing.assert_allclose(run(obs), act, atol=1e-5, rtol=0)
    np.testing.assert_allclose(run(obs[:1]), act[:1], atol=1e-5, rtol=0)  # batch of one, as onboard
    out = run(np.full((2, 40), 1e4, dtype=np.float32))  # far outside training: still a valid action
    assert out.shape == (2, 4) and np.all(np.abs(out) <= 1.0)


def test_wrong_shape_is_a_clear_error(policy, exported):
    module = DeployedPolicy.from_ppo(policy.ppo)
    for bad in (torch.zeros(1, 39), torch.zeros(40)):
        with pytest.raises(ValueError, match=r"expected shape \[batch, 40\]"):
            module(bad)
    # the scripted program keeps the check; TorchScript re-raises it as torch.jit.Error naming ValueError
    with pytest.raises(torch.jit.Error, match=r"ValueError: observation: expected shape \[batch, 40\], got \[1, 39\]"):
        load_torchscript(exported["torchscript"][0])(np.zeros((1, 39), dtype=np.float32))
    # ONNX Runtime checks the declared input [batch, 40] itself and names the expected size
    with pytest.raises(Exception, match="Expected: 40"):
        load_onnx(exported["onnx"][0])(np.zeros((1, 39), dtype=np.float32))


def test_layout_json(exported):
    model, layout = exported["onnx"]
    assert layout == model.with_suffix(".json")
    doc = json.loads(layout.read_text())
    assert doc["input"]["shape"] == ["batch", 40] and doc["control_period_s"] == 0.02
    assert [e["index"] for e in doc["observation"]] == list(range(40))
    assert [a["name"] for a in doc["action"]] == ["thrust", "roll_rate", "pitch_rate", "yaw_rate"]
    assert doc["action"][0]["maps_to"]["range"] == [0.0, 34.0]  # 4 x 8.5 N
    assert doc["action"][3]["maps_to"]["range"] == [-4.0, 4.0]
    assert all(e["norm_std"] > 0 for e in doc["observation"])


def test_layout_names_match_the_observation(policy):
    """Each named entry holds the quantity its name says, read from the simulator state."""
    from scipy.spatial.transform import Rotation

    from agileflight.envs.observation import gate_corners

    cfg = evaluation_env_config(policy.env_cfg, 20, (0.5, 0.5, 0.3), compile=False)
    env = RacingEnv(cfg, resolve_tracks(["splits"]), seed=1)
    obs = env.reset(training=False)
    for _ in range(15):
        obs, *_ = env.step(policy.ppo.act(obs, deterministic=True)[0])
    names = {e["name"]: i for i, e in enumerate(observation_entries())}
    assert len(names) == 40
    o, s = obs[0].numpy(), env.sim.state
    w, x, y, z = s.quat[0].tolist()
    rot = Rotation.from_quat([x, y, z, w]).as_matrix()
    for r in range(3):
        for c in range(2):
            assert o[names[f"R_WB[{r}][{c}]"]] == pytest.approx(rot[r, c], abs=1e-5)
    for k, a in enumerate("xyz"):
        assert o[names[f"vel_{a}"]] == pytest.approx(s.vel[0, k].item(), abs=1e-5)
        assert o[names[f"omega_{a}"]] == pytest.approx(s.omega[0, k].item(), abs=1e-5)
    for k, n in enumerate(("thrust", "roll_rate", "pitch_rate", "yaw_rate")):
        assert o[names[f"prev_action_{n}"]] == pytest.approx(env.action[0, k].item(), abs=1e-6)
    corners = gate_corners(env.gates)[0]
    g = int(env.next_gate[0])
    after = (g + 1) % int(env.gates.count[0])
    for k, c in enumerate(("top_left", "top_right", "bottom_right", "bottom_left")):
        for j, a in enumerate("xyz"):
            want = (corners[g, k, j] - s.pos[0, j]).item()
            assert o[names[f"next_gate_{c}_minus_drone_{a}"]] == pytest.approx(want, abs=1e-4)
            want = (corners[after, k, j] - corners[g, k, j]).item()
            assert o[names[f"gate_after_{c}_minus_next_gate_{c}_{a}"]] == pytest.approx(want, abs=1e-4)
    # top corners are above bottom ones: the name's corner order is the env's
    assert o[names["next_gate_top_left_minus_drone_z"]] > o[names["next_gate_bottom_left_minus_drone_z"]]


def test_export_command(tmp_path):
    from agileflight.cli import main

    out = tmp_path / "p.pt"
    assert main(["export", "--checkpoint", str(CKPT), "--format", "torchscript", "--out", str(out)]) == 0
    assert out.is_file() and len(json.loads(out.with_suffix(".json").read_text())["observation"]) == 40


def test_bench_summary_rows():
    from agileflight.bench.export import summarize

    row = summarize("x", [10e-6] * 98 + [1e-3, 2e-3], period_s=0.02)
    assert row["median_us"] == pytest.approx(10.0)
    assert 10.0 < row["p99_us"] <= 2000.0 and row["max_us"] == pytest.approx(2000.0)
    assert row["margin_ms"] == pytest.approx(20.0 - row["p99_us"] / 1000)
    assert row["p99_share_of_period"] == pytest.approx(row["p99_us"] / 20000)


def test_a_recurrent_actor_is_refused_clearly():
    from agileflight.envs.racing import RacingEnv
    from agileflight.export.policy import DeployedPolicy
    from agileflight.rl.networks import NetworkConfig
    from agileflight.rl.ppo import PPO, PPOConfig

    ppo = PPO(OBS_DIM, RacingEnv.act_dim, PPOConfig(network=NetworkConfig(actor="lstm", lstm_hidden=8)))
    with pytest.raises(ValueError, match="LSTM actor"):
        DeployedPolicy.from_ppo(ppo)


def test_body_frame_layout_names_the_values_the_env_gives():
    from agileflight.envs.racing import EnvConfig

    env = RacingEnv(EnvConfig(observation_frame="body", start_jitter=(0, 0, 0)), resolve_tracks(["splits"]), seed=1)
    obs = env.reset(training=False)
    for _ in range(5):
        obs, *_ = env.step(torch.tensor([[0.3, 0.2, -0.1, 0.4]]))
    entries = observation_entries("body")
    names = {e["name"]: i for i, e in enumerate(entries)}
    assert len(names) == 40 and {e["frame"] for e in entries} == {"body", "-"}
    o, s = obs[0].numpy(), env.sim.state
    from agileflight.sim.dynamics import rotation_matrix
    R = rotation_matrix(s.quat)[0].numpy()
    for k, a in enumerate("xyz"):
        assert o[names[f"up_{a}"]] == pytest.approx(R[2, k], abs=1e-5)
        assert o[names[f"vel_{a}"]] == pytest.approx((R.T @ s.vel[0].numpy())[k], abs=1e-4)
    axis = [o[names[f"next_gate_axis_{a}"]] for a in "xyz"]
    assert sum(v * v for v in axis) == pytest.approx(1.0, abs=1e-5)


def test_layout_names_each_further_gate_observed():
    from agileflight.envs.observation import gate_corners
    from agileflight.envs.racing import EnvConfig

    env = RacingEnv(EnvConfig(gates_observed=4, start_jitter=(0, 0, 0)), resolve_tracks(["splits"]), seed=1)
    obs = env.reset(training=False)
    entries = observation_entries("world", 4)
    names = {e["name"]: i for i, e in enumerate(entries)}
    assert len(names) == len(entries) == obs.shape[1] == 64
    corners, g = gate_corners(env.gates)[0], int(env.next_gate[0])
    count = int(env.gates.count[0])
    for k, before in ((2, "gate_after"), (3, "gate_2_after")):
        a, b = corners[(g + k - 1) % count], corners[(g + k) % count]
        for j, axis in enumerate("xyz"):
            want = (b[0, j] - a[0, j]).item()
            assert obs[0, names[f"gate_{k}_after_top_left_minus_{before}_top_left_{axis}"]].item() == pytest.approx(want, abs=1e-4)
