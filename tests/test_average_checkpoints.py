"""scripts/average_checkpoints.py: the mean of the networks, the last checkpoint's normalizer and
config, a checkpoint that eval reads; checkpoints whose weights do not average are refused."""
import subprocess
import sys
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import average_checkpoints as ac  # noqa: E402

from agileflight.rl.checkpoint import load_checkpoint, save_atomic  # noqa: E402

MODEL = ROOT / "models" / "generalist_state_body_broad" / "model.pt"


@pytest.fixture
def two(tmp_path):
    """The model and a copy with other weights, normalizer and env-steps."""
    a = load_checkpoint(MODEL)
    b = {**a, "ppo": {**a["ppo"]}, "env_steps": a["env_steps"] + 1000}
    gen = torch.Generator().manual_seed(0)
    for net in ("actor", "critic"):
        b["ppo"][net] = {k: v + torch.randn(v.shape, generator=gen, dtype=v.dtype) for k, v in a["ppo"][net].items()}
    b["ppo"]["norm"] = {**a["ppo"]["norm"], "mean": a["ppo"]["norm"]["mean"] + 1.0}
    return save_atomic(tmp_path / "a.pt", a), save_atomic(tmp_path / "b.pt", b), a, b


def test_the_mean_of_the_networks_with_the_last_normalizer(two, tmp_path):
    pa, pb, a, b = two
    out = tmp_path / "mean.pt"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "average_checkpoints.py"), str(pa), str(pb), "--out",
                    str(out)], check=True, timeout=120)
    m = load_checkpoint(out)
    for net in ("actor", "critic"):
        for k, v in m["ppo"][net].items():
            assert torch.allclose(v, (a["ppo"][net][k] + b["ppo"][net][k]) / 2, atol=1e-6), (net, k)
    assert torch.equal(m["ppo"]["norm"]["mean"], b["ppo"]["norm"]["mean"]) and m["env_steps"] == b["env_steps"]
    assert [s["env_steps"] for s in m["averaged_from"]] == [a["env_steps"], b["env_steps"]]
    from agileflight.eval.evaluate import evaluate, load_policy
    from agileflight.tracks.library import load_library_track

    r = evaluate(load_policy(out), [load_library_track("figure8")], runs=1, steps=20, seed=0)
    assert r["runs"] == 1


def test_the_mean_of_one_checkpoint_with_itself_is_that_checkpoint(two):
    pa, _, a, _ = two
    m = ac.average([pa, pa])
    for net in ("actor", "critic"):
        assert all(torch.allclose(m["ppo"][net][k], v) for k, v in a["ppo"][net].items())


def test_checkpoints_whose_weights_do_not_average_are_refused(two, tmp_path):
    pa, _, a, _ = two
    other = {**a, "config": {**a["config"], "env": {**a["config"]["env"], "observation_frame": "world"}}}
    po = save_atomic(tmp_path / "world.pt", other)
    with pytest.raises(ValueError, match="observation_frame"):
        ac.average([pa, po])
    wide = {**a, "ppo": {**a["ppo"], "critic": {**a["ppo"]["critic"], "extra.weight": torch.zeros(2)}}}
    with pytest.raises(ValueError, match="critic has other layers"):
        ac.average([pa, save_atomic(tmp_path / "wide.pt", wide)])
    with pytest.raises(ValueError, match="at least two"):
        ac.average([pa])
