"""Truncated episodes in `PPO.update`: the step limit is not a crash, so the last step of a
truncated episode is bootstrapped from V(final observation), the observation the episode
ended in, and not from the next row of the rollout (already the next episode's first
observation) nor cut like a crash. Checked against advantages computed by hand, slot by
slot, with the critic's values of the rows the update must use.
"""
import copy
import math

import pytest
import torch

import agileflight.rl.ppo as ppo_mod
from agileflight.envs.observation import OBS_DIM
from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.rl.ppo import PPO, PPOConfig, Rollout
from agileflight.tracks.track import Track
from agileflight.training.rollout import EpisodeStats, collect

T, N, D = 5, 3, 4
GAMMA, LAM = 0.9, 0.8


def rollout() -> Rollout:
    """Slot 0 is truncated after step 1, slot 1 crashes at step 2, slot 2 is truncated at the
    last step (T-1), where the row after it would be last_obs."""
    g = torch.Generator().manual_seed(7)
    obs = torch.randn(T, N, D, generator=g)
    rewards = torch.randn(T, N, generator=g)
    term = torch.zeros(T, N, dtype=torch.bool)
    trunc = torch.zeros(T, N, dtype=torch.bool)
    trunc[1, 0] = True
    term[2, 1] = True
    trunc[T - 1, 2] = True
    # the observations the truncated episodes ended in: far from every row of `obs`
    final = torch.randn(2, D, generator=g) + 5.0
    return Rollout(obs, torch.randn(T, N, 2, generator=g), torch.zeros(T, N), rewards, term, trunc,
                   torch.randn(N, D, generator=g), torch.tensor([1, T - 1]), torch.tensor([0, 2]), final, 0)


def critic_of(ppo: PPO, r: Rollout):
    """V(x) as the update will see it: the critic before its first step, the normalizer
    with the rollout already folded in (copies: the update changes both)."""
    norm, critic = copy.deepcopy(ppo.norm), copy.deepcopy(ppo.critic)
    norm.update(r.obs)

    @torch.no_grad()
    def V(x):
        return critic(norm(x)).reshape(x.shape[:-1])

    return V


def by_hand(r: Rollout, V) -> torch.Tensor:
    v = V(r.obs)
    adv = torch.zeros(T, N)
    finals = {(int(t), int(n)): r.trunc_obs[i] for i, (t, n) in enumerate(zip(r.trunc_t, r.trunc_n))}
    for n in range(N):
        carry = 0.0
        for t in reversed(range(T)):
            rew, val = float(r.rewards[t, n]), float(v[t, n])
            if r.terminated[t, n]:  # crash: nothing after it
                delta, carry = rew - val, 0.0
            elif r.truncated[t, n]:  # step limit: bootstrap from the state it ended in
                delta, carry = rew + GAMMA * float(V(finals[(t, n)][None])[0]) - val, 0.0
            else:
                nxt = r.obs[t + 1, n] if t + 1 < T else r.last_obs[n]
                delta = rew + GAMMA * float(V(nxt[None])[0]) - val
            carry = delta + GAMMA * LAM * carry
            adv[t, n] = carry
    return adv


@pytest.fixture
def captured(monkeypatch):
    seen = {}
    real = ppo_mod.compute_gae

    def spy(rewards, values, next_values, terminated, truncated, gamma, lam):
        seen.update(values=values.clone(), next_values=next_values.clone())
        adv, ret = real(rewards, values, next_values, terminated, truncated, gamma, lam)
        seen.update(adv=adv.clone(), ret=ret.clone())
        return adv, ret

    monkeypatch.setattr(ppo_mod, "compute_gae", spy)
    return seen


def test_truncated_steps_bootstrap_from_the_final_observation(captured):
    torch.manual_seed(0)
    ppo = PPO(D, 2, PPOConfig(gamma=GAMMA, gae_lambda=LAM, minibatch=T * N, epochs=1))
    r = rollout()
    V = critic_of(ppo, r)
    ppo.update(r)

    nv = captured["next_values"]
    assert nv[1, 0].item() == pytest.approx(V(r.trunc_obs[:1])[0].item(), abs=1e-6)
    assert nv[T - 1, 2].item() == pytest.approx(V(r.trunc_obs[1:])[0].item(), abs=1e-6)
    # ...and not the row after, which is the next episode's start (or last_obs at the end)
    assert abs(nv[1, 0].item() - V(r.obs[2, 0][None])[0].item()) > 1e-3
    assert abs(nv[T - 1, 2].item() - V(r.last_obs[2][None])[0].item()) > 1e-3

    expected = by_hand(r, V)
    assert torch.allclose(captured["adv"], expected, atol=1e-5), (captured["adv"], expected)
    assert torch.allclose(captured["ret"], expected + V(r.obs), atol=1e-5)


def test_a_truncation_is_not_cut_like_a_crash(captured):
    """The same rollout with the truncations turned into crashes must give other advantages
    exactly at the truncated steps (where V(final) no longer enters)."""
    torch.manual_seed(0)
    ppo = PPO(D, 2, PPOConfig(gamma=GAMMA, gae_lambda=LAM, minibatch=T * N, epochs=1))
    r = rollout()
    V = critic_of(ppo, r)
    ppo.update(r)
    adv_trunc = captured["adv"].clone()
    crash = copy.deepcopy(r)
    crash.terminated = r.terminated | r.truncated
    crash.truncated = torch.zeros_like(r.truncated)
    diff = (adv_trunc - by_hand(crash, V)).abs()
    g_v0 = GAMMA * V(r.trunc_obs[:1])[0].item()
    assert diff[1, 0].item() == pytest.approx(abs(g_v0), abs=1e-5)
    assert diff[:, 1].max().item() < 1e-5  # the crashed slot is the same either way


def test_collect_hands_the_final_observation_of_a_truncated_episode_to_the_update():
    """End to end: the trainer's `collect` lists each truncation with the observation the
    episode ended in (its previous-action values are the step's own action), not the next
    episode's first observation (whose previous action is the hover action)."""
    track = Track("line", positions=[[0.0, 0, 3], [10.0, 0, 3]], yaws=[0.0, math.pi], gate_size=1.5,
                  bounds=[-20, -20, 0, 30, 20, 10], start_position=[-2.0, 0, 3], start_yaw=0.0)
    env = RacingEnv(EnvConfig(max_steps=3, start_jitter=(0.0, 0.0, 0.0)), [track, track], seed=1)
    torch.manual_seed(0)
    ppo = PPO(OBS_DIM, RacingEnv.act_dim, PPOConfig(minibatch=14, epochs=1))
    roll, _, _ = collect(env, ppo, env.reset(), 7, EpisodeStats())
    assert not roll.terminated.any()
    assert roll.truncated.nonzero().tolist() == [[2, 0], [2, 1], [5, 0], [5, 1]]
    assert list(zip(roll.trunc_t.tolist(), roll.trunc_n.tolist())) == [(2, 0), (2, 1), (5, 0), (5, 1)]
    for (t, n), final in zip(zip(roll.trunc_t.tolist(), roll.trunc_n.tolist()), roll.trunc_obs):
        assert torch.allclose(final[12:16], roll.actions[t, n].clamp(-1, 1))  # ended with this step's action
        assert torch.allclose(roll.obs[t + 1, n, 12:16], torch.tensor([env.hover_action[n].item(), 0, 0, 0]))
        assert not torch.allclose(final, roll.obs[t + 1, n])
