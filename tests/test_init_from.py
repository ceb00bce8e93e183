"""Fine-tuning: a run that starts from another run's networks and normalizer."""
from __future__ import annotations

import json

import pytest
import torch

from agileflight.config import from_dict
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.training.config import TrainConfig
from agileflight.training.trainer import Trainer


def _cfg(run: str, **extra) -> TrainConfig:
    base = {"run": run, "num_envs": 8, "rollout_steps": 10, "total_env_steps": 160, "threads": 1,
            "ppo": {"minibatch": 80, "epochs": 1, "network": {"actor_hidden": [32, 32], "critic_hidden": [32, 32]}},
            "tasks": {"tracks": ["oval"]}}
    base.update(extra)
    return from_dict(TrainConfig, base)


def test_init_from_starts_from_the_source_networks_with_a_fresh_optimizer(tmp_path):
    Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True).train()
    src_path = tmp_path / "src" / "checkpoints" / "latest.pt"
    src = load_checkpoint(src_path)["ppo"]
    ft = Trainer(_cfg("ft", init_from=str(src_path), ppo={"minibatch": 80, "epochs": 1, "lr": 2e-4,
                      "network": {"actor_hidden": [32, 32], "critic_hidden": [32, 32]}}), runs_dir=tmp_path, quiet=True)
    for part in ("actor", "critic"):
        mine = getattr(ft.ppo, part).state_dict()
        assert all(torch.equal(mine[k], src[part][k]) for k in mine)
    assert ft.ppo.norm.state_dict().keys() == src["norm"].keys()
    assert all(torch.equal(torch.as_tensor(v), torch.as_tensor(src["norm"][k])) for k, v in ft.ppo.norm.state_dict().items())
    assert ft.ppo.version == 0 and ft.ppo.lr == 2e-4 and not ft.ppo.optimizer.state  # fresh optimizer
    first = json.loads((tmp_path / "ft" / "metrics.jsonl").read_text().splitlines()[0])
    assert first["init_from"] == str(src_path) and first["init_from_env_steps"] == 160
    ft.train()  # and it trains on from there
    assert ft.ppo.version == 2


def test_init_from_a_different_network_is_an_error_naming_the_layer(tmp_path):
    Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True).train()
    src_path = tmp_path / "src" / "checkpoints" / "latest.pt"
    wide = _cfg("ft", init_from=str(src_path),
                ppo={"minibatch": 80, "epochs": 1, "network": {"actor_hidden": [64, 32], "critic_hidden": [32, 32]}})
    with pytest.raises(ValueError, match=r"actor layer net\.0\.weight has shape \(32, 40\).*\(64, 40\)"):
        Trainer(wide, runs_dir=tmp_path, quiet=True)


def test_critic_warmup_holds_the_actor_and_init_from_std_sets_its_std(tmp_path):
    Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True).train()
    src_path = tmp_path / "src" / "checkpoints" / "latest.pt"
    src = load_checkpoint(src_path)["ppo"]

    def fine_tune(run, total):
        cfg = _cfg(run, init_from=str(src_path), init_from_std=0.05, critic_warmup=1, total_env_steps=total,
                   ppo={"minibatch": 80, "epochs": 1, "lr": 2e-4, "lr_schedule": "adaptive",
                        "network": {"actor_hidden": [32, 32], "critic_hidden": [32, 32]}})
        t = Trainer(cfg, runs_dir=tmp_path, quiet=True)
        assert torch.allclose(t.ppo.actor.log_std.exp(), torch.full((4,), 0.05))
        t.train()
        return t

    warm = fine_tune("warm", 80)  # one iteration: the warm-up alone
    assert warm.ppo.version == 1
    actor = warm.ppo.actor.state_dict()
    assert all(torch.equal(actor[k], src["actor"][k]) for k in actor if k != "log_std")
    critic = warm.ppo.critic.state_dict()
    assert not all(torch.equal(critic[k], src["critic"][k]) for k in critic)
    assert warm.ppo.lr == 2e-4  # the adaptive schedule waits for the actor
    on = fine_tune("on", 160)  # and the second iteration moves the actor
    actor = on.ppo.actor.state_dict()
    assert not all(torch.equal(actor[k], src["actor"][k]) for k in actor if k != "log_std")
    with pytest.raises(ValueError, match="critic_warmup"):
        _cfg("bad", critic_warmup=-1)


def test_init_from_widen_grows_hidden_layers_computing_the_same_function(tmp_path):
    Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True).train()
    src_path = tmp_path / "src" / "checkpoints" / "latest.pt"
    src = Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True, resume=True).ppo
    net = {"actor_hidden": [64, 48], "critic_hidden": [64, 32]}
    ft = Trainer(_cfg("ft", init_from=str(src_path), init_from_widen=True,
                      ppo={"minibatch": 80, "epochs": 1, "network": net}), runs_dir=tmp_path, quiet=True)
    assert ft.ppo.actor.net[0].weight.shape == (64, 40) and ft.ppo.critic.net[2].weight.shape == (32, 64)
    obs = torch.randn(256, 40) * 3
    with torch.no_grad():
        assert torch.allclose(ft.ppo.actor(obs)[0], src.actor(obs)[0], atol=1e-6)
        assert torch.equal(ft.ppo.actor.log_std, src.actor.log_std)
        assert torch.allclose(ft.ppo.critic(obs), src.critic(obs), atol=1e-5)
        new_units = torch.tanh(ft.ppo.actor.net[0](obs))[:, 32:]
    assert new_units.abs().mean() > 0.1  # the new units are live, only their fan-out is zero
    ft.train()  # and training moves the new units' outgoing weights
    assert ft.ppo.actor.net[2].weight[:32, 32:].abs().sum() > 0


def test_init_from_widen_refuses_what_is_not_a_wider_hidden_layer(tmp_path):
    Trainer(_cfg("src"), runs_dir=tmp_path, quiet=True).train()
    src_path = tmp_path / "src" / "checkpoints" / "latest.pt"
    narrow = _cfg("ft", init_from=str(src_path), init_from_widen=True,
                  ppo={"minibatch": 80, "epochs": 1, "network": {"actor_hidden": [16, 32], "critic_hidden": [32, 32]}})
    with pytest.raises(ValueError, match=r"actor layer net\.0\.weight has shape \(32, 40\).*only hidden layers can grow"):
        Trainer(narrow, runs_dir=tmp_path, quiet=True)
    deeper = _cfg("ft2", init_from=str(src_path), init_from_widen=True,
                  ppo={"minibatch": 80, "epochs": 1, "network": {"actor_hidden": [32, 32, 32], "critic_hidden": [32, 32]}})
    with pytest.raises(ValueError, match=r"actor layer net\.6\.weight is missing"):
        Trainer(deeper, runs_dir=tmp_path, quiet=True)
    with pytest.raises(ValueError, match="init_from_widen"):
        _cfg("bad", init_from_widen=True)
