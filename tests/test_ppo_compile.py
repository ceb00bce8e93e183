"""`ppo.compile`: the compiled minibatch loss makes the same update as the eager one."""
import copy

import pytest
import torch

from agileflight.rl.networks import NetworkConfig
from agileflight.rl.ppo import PPO, PPOConfig, Rollout

T, N, D, A = 8, 64, 40, 4


def rollout(version: int = 0) -> Rollout:
    g = torch.Generator().manual_seed(3)
    z = torch.zeros(0, dtype=torch.long)
    return Rollout(torch.randn(T, N, D, generator=g), torch.randn(T, N, A, generator=g), -torch.rand(T, N, generator=g),
                   torch.randn(T, N, generator=g), torch.zeros(T, N, dtype=torch.bool), torch.zeros(T, N, dtype=torch.bool),
                   torch.randn(N, D, generator=g), z, z, torch.zeros(0, D), version)


def test_the_compiled_update_matches_the_eager_one():
    cfg = dict(epochs=2, minibatch=128, network=NetworkConfig(actor_hidden=[32, 32], critic_hidden=[32, 32]))
    torch.manual_seed(0)
    eager = PPO(D, A, PPOConfig(**cfg))
    compiled = PPO(D, A, PPOConfig(**cfg, compile=True))
    compiled.actor.load_state_dict(eager.actor.state_dict())
    compiled.critic.load_state_dict(eager.critic.state_dict())
    assert eager._minibatch_loss == eager._losses and compiled._minibatch_loss != compiled._losses
    r = rollout()
    torch.manual_seed(1)
    a = eager.update(copy.deepcopy(r))
    torch.manual_seed(1)  # the same minibatch order
    b = compiled.update(copy.deepcopy(r))
    for k in ("policy_loss", "value_loss", "approx_kl"):
        assert b[k] == pytest.approx(a[k], rel=1e-3, abs=1e-6), k
    for (name, p), q in zip(eager.actor.state_dict().items(), compiled.actor.state_dict().values()):
        assert torch.allclose(p, q, atol=1e-5), name
    for p, q in zip(eager.critic.parameters(), compiled.critic.parameters()):
        assert torch.allclose(p, q, atol=1e-5)


def test_compile_is_for_the_mlp_actor():
    with pytest.raises(ValueError, match="compile"):
        PPOConfig(compile=True, network=NetworkConfig(actor="lstm"))
