"""The LSTM actor: state resets at episode starts, the chunked re-run reproduces acting, and
its PPO update learns; the MLP path and its configs are unchanged."""
import pytest
import torch

from agileflight.config import ConfigError, from_dict, to_dict
from agileflight.rl.networks import Actor, NetworkConfig
from agileflight.rl.ppo import PPO, PPOConfig, Rollout
from agileflight.rl.recurrent import RecurrentActor, SequenceChunks, chunk_start_states, sequence_log_prob

D, A = 3, 2


def lstm_ppo(seed: int = 0, sharp: bool = False, **ppo) -> PPO:
    torch.manual_seed(seed)
    net = NetworkConfig(actor="lstm", lstm_hidden=16, actor_hidden=[16])
    out = PPO(D, A, PPOConfig(network=net, **ppo))
    if sharp:  # means that move with the state: a wrong state shows in the ratio (init gain is 0.01)
        with torch.no_grad():
            out.actor.head[-1].weight.mul_(100.0)
    return out


class CueEnv:
    """A memory task: the first observation of an episode shows a cue in {-1, 1}, later ones
    show zeros; every step pays -(a_0 - cue)^2. Episodes end at random (p_done)."""

    def __init__(self, n: int, p_done: float = 0.15, seed: int = 0):
        self.n, self.p_done = n, p_done
        self.gen = torch.Generator().manual_seed(seed)
        self.cue = self._draw(n)
        self.first = torch.ones(n, dtype=torch.bool)

    def _draw(self, k):
        return torch.randint(0, 2, (k,), generator=self.gen).float() * 2 - 1

    def obs(self):
        o = torch.zeros(self.n, D)
        o[:, 0] = torch.where(self.first, self.cue, torch.zeros(self.n))
        o[:, 1] = self.first.float()
        return o

    def step(self, a):
        r = -(a[:, 0].clamp(-1, 1) - self.cue).pow(2)
        done = torch.rand(self.n, generator=self.gen) < self.p_done
        self.first = done.clone()
        self.cue = torch.where(done, self._draw(self.n), self.cue)
        return self.obs(), r, done


def collect(ppo: PPO, env: CueEnv, obs, state, starts, T: int):
    """What the trainer's collect() does for an LSTM actor."""
    hidden = (state[0].clone(), state[1].clone())
    buf = {k: [] for k in ("obs", "act", "logp", "rew", "done", "starts")}
    for _ in range(T):
        a, logp, state = ppo.act_recurrent(obs, state, starts)
        buf["obs"].append(obs)
        buf["act"].append(a)
        buf["logp"].append(logp)
        buf["starts"].append(starts)
        obs, r, done = env.step(a)
        buf["rew"].append(r)
        buf["done"].append(done)
        starts = done  # the next step begins a new episode: its state is zeroed first
    st = {k: torch.stack(v) for k, v in buf.items()}
    n = obs.shape[0]
    roll = Rollout(st["obs"], st["act"], st["logp"], st["rew"], st["done"], torch.zeros_like(st["done"]), obs.clone(),
                   torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long), torch.zeros(0, D), ppo.version,
                   hidden=hidden, starts=st["starts"])
    return roll, obs, state, starts


def warm_rollout(ppo: PPO, n=6, T=12, seed=0):
    """A rollout that begins mid-episode (non-zero stored state) and holds episode ends."""
    env = CueEnv(n, seed=seed)
    obs, state, starts = env.obs(), ppo.initial_state(n), torch.ones(n, dtype=torch.bool)
    _, obs, state, starts = collect(ppo, env, obs, state, starts, 5)
    roll, *_ = collect(ppo, env, obs, state, starts, T)
    assert roll.hidden[0].abs().sum() > 0 and roll.starts[1:].any()
    return roll


def test_a_done_zeroes_the_state_before_the_next_step():
    ppo = lstm_ppo()
    obs = torch.randn(3, D)
    fresh = ppo.initial_state(3)
    _, _, state = ppo.act_recurrent(obs, fresh, torch.zeros(3, dtype=torch.bool))
    assert state[0].abs().min() > 0  # the state carries something
    starts = torch.tensor([True, False, True])
    a, _, after = ppo.act_recurrent(obs, state, starts, deterministic=True)
    a_fresh, _, after_fresh = ppo.act_recurrent(obs, fresh, torch.zeros(3, dtype=torch.bool), deterministic=True)
    a_cont, _, _ = ppo.act_recurrent(obs, state, torch.zeros(3, dtype=torch.bool), deterministic=True)
    assert torch.equal(a[starts], a_fresh[starts]) and torch.equal(after[1][starts], after_fresh[1][starts])
    assert torch.equal(a[1], a_cont[1])
    assert not torch.allclose(a_cont[0], a_fresh[0])  # memory matters: without the reset it would differ


@pytest.mark.parametrize("bptt", [12, 5, 4, 1])
def test_the_chunked_re_run_reproduces_the_behaviour_log_probs(bptt):
    ppo = lstm_ppo(sharp=True)
    r = warm_rollout(ppo, T=12)
    obs = ppo.norm(r.obs)
    logp = sequence_log_prob(ppo.actor, obs, r.actions, r.starts, r.hidden, bptt)
    assert torch.allclose(logp, r.logp, atol=1e-5)
    # without the stored state, or without the resets, the re-run is another policy's
    cold = sequence_log_prob(ppo.actor, obs, r.actions, r.starts, ppo.initial_state(6), bptt)
    no_reset = sequence_log_prob(ppo.actor, obs, r.actions, torch.zeros_like(r.starts), r.hidden, bptt)
    assert (cold - r.logp).abs().max() > 1e-2 and (no_reset - r.logp).abs().max() > 1e-2


def test_chunk_start_states_are_the_full_pass_states_and_padding_is_masked():
    ppo = lstm_ppo()
    r = warm_rollout(ppo, T=10)
    obs = ppo.norm(r.obs)
    (h, c), means = chunk_start_states(ppo.actor, obs, r.starts, r.hidden, 4)
    assert h.shape == (3, 6, 16) and means.shape == (10, 6, A)
    assert torch.equal(h[0], r.hidden[0])  # chunk 0 starts from the rollout's stored state
    with torch.no_grad():
        _, s4 = ppo.actor.unroll(obs[:4], r.hidden, r.starts[:4])
    assert torch.allclose(h[1], s4[0], atol=1e-6) and torch.allclose(c[1], s4[1], atol=1e-6)
    ch = SequenceChunks.build(10, 6, 4, (h, c))
    assert ch.count == 18 and int(ch.valid.sum()) == 60  # 10 steps x 6 slots, the rest padding
    assert ch.time[:, 12:].tolist() == [[8] * 6, [9] * 6, [9] * 6, [9] * 6]  # chunk 2: steps 8, 9 + padding


def test_the_sequence_update_starts_at_ratio_one():
    ppo = lstm_ppo(sharp=True, epochs=1, minibatch=24, bptt=4, lr_schedule="constant", lr=1e-9)
    ppo.norm.count = 1e15  # the update's statistics step must not move the normalization
    r = warm_rollout(ppo, T=12)
    out = ppo.update(r)
    assert out["approx_kl"] < 1e-8 and out["clip_frac"] == 0.0
    # the same rollout with the wrong stored state: the update sees another policy's samples
    ppo2 = lstm_ppo(sharp=True, epochs=1, minibatch=24, bptt=4, lr_schedule="constant", lr=1e-9)
    ppo2.norm.count = 1e15
    r2 = warm_rollout(ppo2, T=12)
    r2.hidden = ppo2.initial_state(6)
    assert ppo2.update(r2)["approx_kl"] > 1e-4


def test_lagged_sequences_clip_against_the_policy_at_update_start():
    ppo = lstm_ppo(sharp=True, epochs=1, minibatch=24, bptt=4, lr_schedule="constant", lr=1e-9)
    ppo.norm.count = 1e15
    r = warm_rollout(ppo, T=12)
    with torch.no_grad():
        ppo.actor.log_std.sub_(0.3)  # the learner moved on since these samples were acted
    ppo.version = 1
    assert ppo.update(r)["approx_kl"] < 1e-7


def test_updates_change_the_lstm_keep_shapes_and_learn_the_memory_task():
    ppo = lstm_ppo(seed=1, epochs=4, minibatch=64, bptt=8, lr=3e-3, lr_schedule="constant", gamma=0.5)
    before = {k: v.clone() for k, v in ppo.actor.state_dict().items()}
    env = CueEnv(32, p_done=0.2, seed=1)
    obs, state, starts = env.obs(), ppo.initial_state(32), torch.ones(32, dtype=torch.bool)
    returns = []
    for _ in range(15):
        r, obs, state, starts = collect(ppo, env, obs, state, starts, 16)
        returns.append(float(r.rewards.mean()))
        ppo.update(r)
    after = ppo.actor.state_dict()
    assert all(after[k].shape == v.shape for k, v in before.items())
    assert not torch.equal(after["cell.weight_hh"], before["cell.weight_hh"])
    # a memoryless policy earns at best -0.8: a_0 = 0 against the +-1 cue on the 80% of steps
    # that do not show it
    assert returns[0] < -1.0 and sum(returns[-3:]) / 3 > -0.4


def test_config_defaults_keep_the_mlp_actor_and_its_checkpoints():
    cfg = PPOConfig()
    assert cfg.network.actor == "mlp" and cfg.bptt == 25 and cfg.network.lstm_hidden == 128
    torch.manual_seed(0)
    mlp = PPO(D, A, cfg)
    assert type(mlp.actor) is Actor
    # a checkpoint written before these options existed: config without them, same weights
    old_cfg = to_dict(cfg)
    del old_cfg["bptt"], old_cfg["network"]["actor"], old_cfg["network"]["lstm_hidden"]
    again = PPO(D, A, from_dict(PPOConfig, old_cfg))
    again.load_state_dict(mlp.state_dict())
    x = torch.randn(4, D)
    assert torch.equal(again.act(x, deterministic=True)[0], mlp.act(x, deterministic=True)[0])
    with pytest.raises(ConfigError, match="actor"):
        NetworkConfig(actor="gru")
    with pytest.raises(ConfigError, match="bptt"):
        PPOConfig(bptt=0)
    lstm = lstm_ppo()
    assert type(lstm.actor) is RecurrentActor
    with pytest.raises(TypeError, match="act_recurrent"):
        lstm.act(x)
    with pytest.raises(ValueError, match="hidden"):
        r = warm_rollout(lstm)
        r.hidden = None
        lstm.update(r)


def test_rollouts_of_lstm_actors_join_with_their_states():
    ppo = lstm_ppo()
    a, b = warm_rollout(ppo, n=6, seed=0), warm_rollout(ppo, n=6, seed=1)
    j = Rollout.cat([a, b])
    assert j.hidden[0].shape == (12, 16) and torch.equal(j.hidden[1][6:], b.hidden[1])
    assert j.starts.shape == (12, 12) and torch.equal(j.starts[:, :6], a.starts)


def test_an_lstm_actor_on_the_racing_env_the_way_collect_will_carry_it():
    """The trainer's wiring: state and starts carried across rollouts, a done or a new track
    resets a slot; the update re-runs the racing rollout as it was acted."""
    from agileflight.envs.observation import OBS_DIM
    from agileflight.envs.racing import EnvConfig, RacingEnv
    from agileflight.tracks.library import load_library_track

    torch.manual_seed(0)
    env = RacingEnv(from_dict(EnvConfig, {"max_steps": 7, "sim": {"compile": False}}),
                    [load_library_track("oval")] * 3, seed=0)
    net = NetworkConfig(actor="lstm", lstm_hidden=8, actor_hidden=[8], critic_hidden=[8])
    ppo = PPO(OBS_DIM, RacingEnv.act_dim, PPOConfig(network=net, bptt=4, minibatch=12, epochs=1))
    ppo.norm.count = 1e15  # keep the normalization still, so the re-run is comparable
    obs = env.reset()
    state, starts = ppo.initial_state(3), torch.ones(3, dtype=torch.bool)
    for it in range(2):
        hidden = (state[0].clone(), state[1].clone())
        b = {k: [] for k in ("obs", "act", "logp", "rew", "term", "trunc", "starts")}
        trunc_t, trunc_n, trunc_obs = [], [], []
        for t in range(10):
            a, logp, state = ppo.act_recurrent(obs, state, starts)
            b["obs"].append(obs), b["act"].append(a), b["logp"].append(logp), b["starts"].append(starts)
            obs, r, term, trunc, info = env.step(a)
            b["rew"].append(r), b["term"].append(term), b["trunc"].append(trunc)
            for n in trunc.nonzero().flatten().tolist():
                trunc_t.append(t), trunc_n.append(n), trunc_obs.append(info["final_obs"][n])
            starts = info["done"].clone()
        st = {k: torch.stack(v) for k, v in b.items()}
        roll = Rollout(st["obs"], st["act"], st["logp"], st["rew"], st["term"], st["trunc"], obs.clone(),
                       torch.tensor(trunc_t, dtype=torch.long), torch.tensor(trunc_n, dtype=torch.long),
                       torch.stack(trunc_obs) if trunc_obs else torch.zeros(0, OBS_DIM), ppo.version,
                       hidden=hidden, starts=st["starts"])
        assert roll.starts[1:].any()  # max_steps 7: episodes end inside the rollout
        rerun = sequence_log_prob(ppo.actor, ppo.norm(roll.obs), roll.actions, roll.starts, roll.hidden, 4)
        assert torch.allclose(rerun, roll.logp, atol=1e-5)
        ppo.update(roll)
        env.set_tracks([0], [load_library_track("figure8")])  # a task switch: slot 0 starts anew
        obs = env.observation()
        starts[0] = True
    assert ppo.version == 2
