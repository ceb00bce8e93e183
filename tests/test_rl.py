"""PPO pieces with hand-computed numbers, and a short training run whose return must rise."""
import math

import numpy as np
import pytest
import torch

from agileflight.config import ConfigError
from agileflight.rl.networks import NetworkConfig
from agileflight.rl.normalizer import RunningNorm
from agileflight.rl.ppo import PPO, PPOConfig, Rollout, clipped_surrogate, compute_gae


def test_gae_with_a_truncation_and_a_crash():
    # one slot, 4 steps: truncated after step 1 (bootstrap from V(final) = 2), crash at step 3
    r = torch.tensor([[1.0], [1.0], [1.0], [1.0]])
    v = torch.tensor([[0.5], [0.5], [0.5], [0.5]])
    nv = torch.tensor([[0.5], [2.0], [0.5], [9.9]])  # 9.9 must be ignored: terminated
    term = torch.tensor([[False], [False], [False], [True]])
    trunc = torch.tensor([[False], [True], [False], [False]])
    g, lam = 0.9, 0.8
    adv, ret = compute_gae(r, v, nv, term, trunc, g, lam)
    d3 = 1.0 - 0.5
    d2 = 1.0 + g * 0.5 - 0.5
    a3, a2 = d3, d2 + g * lam * d3
    d1 = 1.0 + g * 2.0 - 0.5
    d0 = 1.0 + g * 0.5 - 0.5
    a1, a0 = d1, d0 + g * lam * d1
    assert adv[:, 0].tolist() == pytest.approx([a0, a1, a2, a3])
    assert ret[:, 0].tolist() == pytest.approx([a0 + 0.5, a1 + 0.5, a2 + 0.5, a3 + 0.5])


def test_clipped_surrogate_by_hand():
    ratio = torch.tensor([1.5, 0.5, 1.1, 0.7])
    adv = torch.tensor([1.0, 1.0, -1.0, -1.0])
    # A>0: min(r, clip(r)) A -> 1.2, 0.5 ; A<0: max -> -1.1, -0.8
    expected = -(1.2 + 0.5 - 1.1 - 0.8) / 4
    assert clipped_surrogate(ratio, adv, 0.2).item() == pytest.approx(expected)
    w = torch.tensor([2.0, 1.0, 0.5, 1.0])
    assert clipped_surrogate(ratio, adv, 0.2, w).item() == pytest.approx(-(2 * 1.2 + 0.5 - 0.5 * 1.1 - 0.8) / 4)


def test_lagged_samples_clip_and_adapt_against_the_policy_at_update_start():
    """A rollout acted by an older policy (cluster, max_policy_lag 1): the KL that adapts the
    learning rate is the update's own step, not the distance to the behaviour policy."""
    torch.manual_seed(0)
    cfg = PPOConfig(minibatch=64, epochs=1, lr_schedule="constant", lr=1e-9)
    ppo = PPO(3, 2, cfg)
    r = tiny_rollout(N=8, T=8, version=0)
    ppo.norm.update(r.obs)  # as the update will, so that only the actor's change counts
    with torch.no_grad():
        ppo.actor.log_std.add_(0.3)  # the policy that acted: 0.3 wider than the current one
        behaviour = ppo.actor.distribution(ppo.norm(r.obs.reshape(-1, 3)))
        r.logp = behaviour.log_prob(r.actions.reshape(-1, 2)).sum(-1).reshape(8, 8)
        ppo.actor.log_std.sub_(0.3)
    ppo.version = 1  # one update since: the samples are one version old
    lagged = ppo.update(r)["approx_kl"]
    ppo.version = 0  # the same samples presented as on-policy: measured from the behaviour
    on_policy = ppo.update(r)["approx_kl"]
    assert lagged < 1e-6 < 0.01 < on_policy


def test_running_norm_matches_the_whole_batch():
    g = torch.Generator().manual_seed(0)
    x = torch.randn(1000, 5, generator=g) * torch.tensor([1.0, 2, 3, 4, 5]) + 7
    n = RunningNorm(5)
    n.update(x[:300])
    n.update(x[300:])
    assert torch.allclose(n.mean, x.double().mean(0), atol=1e-9)
    assert torch.allclose(n.var, x.double().var(0, unbiased=False), atol=1e-6)
    z = n(x)
    assert torch.allclose(z.mean(0), torch.zeros(5), atol=1e-5)
    m = RunningNorm(5)
    m.load_state_dict(n.state_dict())
    assert torch.equal(m(x), z)


def tiny_rollout(T=8, N=4, D=3, version=0):
    g = torch.Generator().manual_seed(1)
    return Rollout(torch.randn(T, N, D, generator=g), torch.randn(T, N, 2, generator=g), torch.randn(T, N, generator=g) - 2,
                   torch.randn(T, N, generator=g), torch.zeros(T, N, dtype=torch.bool), torch.zeros(T, N, dtype=torch.bool),
                   torch.randn(N, D, generator=g), torch.tensor([2]), torch.tensor([1]), torch.randn(1, D, generator=g), version)


def test_update_counts_versions_and_weight_decay_shrinks_weights():
    cfg = PPOConfig(minibatch=16, epochs=2, weight_decay=0.0)
    ppo = PPO(3, 2, cfg)
    stats = ppo.update(tiny_rollout())
    assert ppo.version == 1 and stats["version"] == 1
    for k in ("policy_loss", "value_loss", "entropy", "approx_kl", "lr"):
        assert math.isfinite(stats[k])
    # the same update with L2 leaves smaller weights
    norms = []
    for wd in (0.0, 1.0):
        torch.manual_seed(0)
        p = PPO(3, 2, PPOConfig(minibatch=16, epochs=2, weight_decay=wd, lr_schedule="constant", lr=1e-2))
        for _ in range(5):
            p.update(tiny_rollout())
        norms.append(sum(float(w.detach().pow(2).sum()) for w in p.critic.parameters()))
    assert norms[1] < norms[0]


def test_update_norm_false_holds_the_normalizer_and_train_actor_false_the_actor():
    held = PPO(3, 2, PPOConfig(minibatch=16, epochs=2, update_norm=False))
    before = held.norm.state_dict()
    held.update(tiny_rollout())
    assert torch.equal(held.norm.mean, before["mean"]) and held.norm.count == before["count"]
    moving = PPO(3, 2, PPOConfig(minibatch=16, epochs=2))
    moving.update(tiny_rollout())
    assert moving.norm.count > before["count"]
    actor = {k: v.clone() for k, v in held.actor.state_dict().items()}
    critic = {k: v.clone() for k, v in held.critic.state_dict().items()}
    lr = held.lr
    held.update(tiny_rollout(), train_actor=False)
    assert all(torch.equal(held.actor.state_dict()[k], v) for k, v in actor.items())
    assert not all(torch.equal(held.critic.state_dict()[k], v) for k, v in critic.items())
    assert held.lr == lr


def test_bf16_networks_stay_float32_and_near_their_float32_twins():
    torch.manual_seed(0)
    fp32 = PPO(3, 2, PPOConfig(minibatch=16, epochs=1))
    bf16 = PPO(3, 2, PPOConfig(minibatch=16, epochs=1, network=NetworkConfig(bf16=True)))
    bf16.load_state_dict(fp32.state_dict())
    obs = torch.randn(64, 3) * 3
    a32, a16 = fp32.act(obs, deterministic=True)[0], bf16.act(obs, deterministic=True)[0]
    assert a16.dtype == torch.float32 and bf16.critic(obs).dtype == torch.float32
    assert not torch.equal(a16, a32)  # the layers did run in bfloat16
    assert torch.allclose(a16, a32, atol=2e-2) and torch.allclose(bf16.critic(obs), fp32.critic(obs), atol=5e-2)
    r = tiny_rollout()
    stats = bf16.update(r)
    assert all(p.dtype == torch.float32 for p in bf16.params) and math.isfinite(stats["policy_loss"])
    with pytest.raises(ConfigError, match="bf16"):
        NetworkConfig(actor="lstm", bf16=True)


def test_rollout_cat_offsets_truncations():
    a, b = tiny_rollout(N=4), tiny_rollout(N=3, version=2)
    c = Rollout.cat([a, b])
    assert c.obs.shape[1] == 7 and c.trunc_n.tolist() == [1, 5] and c.version == 0


def test_state_round_trip_is_exact():
    ppo = PPO(3, 2, PPOConfig(minibatch=16, epochs=1))
    ppo.update(tiny_rollout())
    other = PPO(3, 2, PPOConfig(minibatch=16, epochs=1))
    other.load_state_dict(ppo.state_dict())
    obs = torch.randn(5, 3)
    assert torch.equal(ppo.act(obs, deterministic=True)[0], other.act(obs, deterministic=True)[0])
    assert other.version == 1


@pytest.mark.slow
@pytest.mark.parametrize("bf16", [False, True])
def test_short_training_on_an_easy_track_raises_the_return(tmp_path, bf16):
    from agileflight.config import from_dict
    from agileflight.training.config import TrainConfig
    from agileflight.training.trainer import Trainer

    cfg = from_dict(TrainConfig, {
        "run": "easy", "num_envs": 128, "rollout_steps": 50, "total_env_steps": 128 * 50 * 40, "log_every_s": 0.0,
        "threads": 1, "env": {"max_steps": 300, "start_jitter": [0.3, 0.3, 0.2]},
        "ppo": {"minibatch": 1600, "epochs": 4,
                "network": {"actor_hidden": [64, 64], "critic_hidden": [64, 64], "bf16": bf16}},
        "tasks": {"tracks": ["oval"]},
    })
    trainer = Trainer(cfg, runs_dir=tmp_path, quiet=True)
    trainer.train()
    lines = [__import__("json").loads(l) for l in (tmp_path / "easy" / "metrics.jsonl").read_text().splitlines()]
    rets = [l["ep_return"] for l in lines if l["episodes"]]
    first, last = np.mean(rets[:5]), np.mean(rets[-5:])
    assert last > first + 2.0, (first, last)
    assert (tmp_path / "easy" / "checkpoints" / "latest.pt").exists()


def test_experiment_configs_load_and_extend(tmp_path):
    from agileflight.config import ConfigError
    from agileflight.training.config import load_train_config

    base = load_train_config("configs/experiments/generalist_state.yaml")
    sp = load_train_config("configs/experiments/generalist_state_spearman.yaml")
    assert sp.tasks.switching.rule == "spearman" and sp.ppo.weight_decay == base.ppo.weight_decay == 1e-5
    assert sp.tasks.generator == "spline" and sp.run == "generalist_state_spearman"
    assert load_train_config("configs/experiments/generalist_state_uniform_gen.yaml").tasks.generator == "uniform"
    bad = tmp_path / "bad.yaml"
    bad.write_text("run: x\nppo: {epochz: 3}\ntasks: {tracks: [splits]}\n")
    with pytest.raises(ConfigError, match="bad.yaml: ppo.epochz: unknown key"):
        load_train_config(bad)


def test_numbers_without_a_dot_read_as_numbers(tmp_path):
    """YAML 1.1 reads 5e7 and 3e-4 as strings; a config or an override means the number."""
    from agileflight.config import ConfigError
    from agileflight.training.config import load_train_config

    cfg = load_train_config("configs/experiments/st_splits.yaml", ["total_env_steps=5e7", "ppo.lr=3e-4"])
    assert cfg.total_env_steps == 50_000_000 and isinstance(cfg.total_env_steps, int)
    assert cfg.ppo.lr == pytest.approx(3e-4)
    with pytest.raises(ConfigError, match="total_env_steps: expected an integer, got 5.5"):
        load_train_config("configs/experiments/st_splits.yaml", ["total_env_steps=5.5e0"])
    with pytest.raises(ConfigError, match="ppo.lr: expected a number, got 'fast'"):
        load_train_config("configs/experiments/st_splits.yaml", ["ppo.lr=fast"])


def test_bf16_warning_names_the_setting_where_bfloat16_is_emulated(monkeypatch):
    """The warning follows oneDNN's own answer on a CPU and is silent on CUDA."""
    from agileflight.rl import networks

    monkeypatch.setattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", lambda: False)
    assert networks.bf16_slow_here("cpu") and not networks.bf16_slow_here("cuda")
    assert "dagger.bf16=false" in networks.bf16_warning("cpu", "dagger.bf16")
    assert networks.bf16_warning("cuda:0", "dagger.bf16") == ""
    monkeypatch.setattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", lambda: True)
    assert networks.bf16_warning("cpu", "ppo.network.bf16") == ""
