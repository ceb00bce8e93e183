"""PPO: the rollout a worker produces, GAE, and the clipped-surrogate update.

Read top to bottom as CleanRL's: `compute_gae` turns a rollout and critic values into
advantages; `PPO.update` runs the minibatch epochs. The learner owns the critic, so values
are computed here from the raw observations the rollout carries, not by the actors.

With `network.actor: lstm` the actor is recurrent (agileflight/rl/recurrent.py): it acts
with `act_recurrent`, the rollout carries the state at its start and the episode starts, and
`update` runs its epochs over chunks of `bptt` steps of whole slot sequences instead of over
shuffled single steps. The MLP path is untouched by this.

With `network.actor: cnn` the actor sees the onboard image beside the observation's first
`actor_state_dim` values (agileflight/rl/vision.py) and the critic the whole observation (the
asymmetric actor-critic of the paper's vision agent): `act` takes the images, the rollout
carries them as uint8 and each minibatch turns its own into floats.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from agileflight.config import require
from agileflight.rl.networks import Actor, Critic, NetworkConfig, widen_mlp_state
from agileflight.rl.normalizer import RunningNorm
from agileflight.rl.recurrent import LSTMState, RecurrentActor, SequenceChunks, chunk_start_states
from agileflight.rl.vision import VisionActor


@dataclass
class PPOConfig:
    gamma: float = 0.99  # discount
    gae_lambda: float = 0.95  # GAE lambda
    clip: float = 0.2  # surrogate clip range
    epochs: int = 5  # passes over each batch
    minibatch: int = 16384  # samples per gradient step
    value_coef: float = 0.5  # weight of the value loss
    entropy_coef: float = 0.0  # entropy bonus
    max_grad_norm: float = 1.0  # gradient clipping
    lr: float = 3e-4  # initial learning rate
    lr_schedule: str = "adaptive"  # adaptive (KL target) | linear | constant
    lr_min: float = 1e-5
    lr_max: float = 1e-3  # cap for the adaptive schedule: early spikes destabilize training
    kl_target: float = 0.01
    weight_decay: float = 0.0  # the paper's L2 knob (Adam weight decay); 1e-5 for the generalist
    normalize_advantages: bool = True
    # fold each rollout's observations into the input normalizer; false holds its statistics, as
    # a distilled student needs (it regressed its labels on fixed statistics, from only 12,800
    # samples, which each update's rollout would move halfway)
    update_norm: bool = True
    bptt: int = 25  # with network.actor: lstm, steps per truncated-BPTT chunk
    # torch.compile the MLP actor's minibatch loss (forward and backward): about 15 s once per
    # process, then fused element-wise work (tanh and its gradient, the Gaussian log-probability)
    compile: bool = False
    network: NetworkConfig = field(default_factory=NetworkConfig)

    def __post_init__(self) -> None:
        require(0 < self.gamma <= 1, "gamma", "must be in (0, 1]")
        require(0 <= self.gae_lambda <= 1, "gae_lambda", "must be in [0, 1]")
        require(self.epochs >= 1, "epochs", "must be >= 1")
        require(self.minibatch >= 1, "minibatch", "must be >= 1")
        require(self.lr_schedule in ("adaptive", "linear", "constant"), "lr_schedule", f"unknown {self.lr_schedule!r}")
        require(self.weight_decay >= 0, "weight_decay", "must be >= 0")
        require(self.bptt >= 1, "bptt", "must be >= 1")
        require(not self.compile or self.network.actor == "mlp", "compile", "is for the mlp actor")


@dataclass
class Rollout:
    """T steps of N slots, as acted by policy `version`. Observations are raw (unnormalized).

    `trunc_t, trunc_n, trunc_obs` list the slots that hit the step limit, with the observation
    they ended in, so that their last value is bootstrapped instead of cut.

    For a recurrent actor only: `hidden` is its state (h, c) [N, H] as the rollout starts
    (before step 0's reset) and `starts` [T, N] marks the steps whose observation begins an
    episode (the previous step ended one, or the slot got a new track): the state is zeroed
    before those steps.
    """

    obs: torch.Tensor  # [T, N, D]
    actions: torch.Tensor  # [T, N, A] sampled (unclipped) actions
    logp: torch.Tensor  # [T, N] behaviour log-probabilities
    rewards: torch.Tensor  # [T, N]
    terminated: torch.Tensor  # [T, N] bool: crash, no bootstrap
    truncated: torch.Tensor  # [T, N] bool: step limit, bootstrap from trunc_obs
    last_obs: torch.Tensor  # [N, D] observation after the last step
    trunc_t: torch.Tensor  # [K] long
    trunc_n: torch.Tensor  # [K] long
    trunc_obs: torch.Tensor  # [K, D]
    version: int  # policy version that acted
    hidden: LSTMState | None = None  # recurrent actor: (h, c) [N, H] at the rollout's start
    starts: torch.Tensor | None = None  # recurrent actor: [T, N] bool, state reset before the step
    images: torch.Tensor | None = None  # CNN actor: [T, N, H, W] uint8, the image beside obs[t]

    @property
    def num_steps(self) -> int:
        return self.obs.shape[0] * self.obs.shape[1]

    def crash_rates(self) -> np.ndarray:
        """[N] float64: each slot's crashes per env-step over the rollout (failed-track replay
        ranks the tracks it switches out by them)."""
        return self.terminated.to(torch.float64).mean(0).cpu().numpy()

    @staticmethod
    def cat(rollouts: list["Rollout"]) -> "Rollout":
        """Join rollouts of equal length along the slot axis (for one update)."""
        if len(rollouts) == 1:
            return rollouts[0]
        offs, ts, ns, os = 0, [], [], []
        for r in rollouts:
            ts.append(r.trunc_t)
            ns.append(r.trunc_n + offs)
            os.append(r.trunc_obs)
            offs += r.obs.shape[1]
        return Rollout(
            obs=torch.cat([r.obs for r in rollouts], 1),
            actions=torch.cat([r.actions for r in rollouts], 1),
            logp=torch.cat([r.logp for r in rollouts], 1),
            rewards=torch.cat([r.rewards for r in rollouts], 1),
            terminated=torch.cat([r.terminated for r in rollouts], 1),
            truncated=torch.cat([r.truncated for r in rollouts], 1),
            last_obs=torch.cat([r.last_obs for r in rollouts], 0),
            trunc_t=torch.cat(ts), trunc_n=torch.cat(ns), trunc_obs=torch.cat(os),
            version=min(r.version for r in rollouts),
            hidden=None if rollouts[0].hidden is None else
            tuple(torch.cat([r.hidden[i] for r in rollouts], 0) for i in range(2)),
            starts=None if rollouts[0].starts is None else torch.cat([r.starts for r in rollouts], 1),
            images=None if rollouts[0].images is None else torch.cat([r.images for r in rollouts], 1),
        )


def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    next_values: torch.Tensor,
    terminated: torch.Tensor,
    truncated: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Advantages and returns [T, N].

    next_values[t] is V of the state after step t: the final state for truncated steps,
    ignored (zero) for terminated steps. The advantage chain is cut at every episode end.
    """
    T = rewards.shape[0]
    not_term = (~terminated).to(rewards.dtype)
    not_done = (~(terminated | truncated)).to(rewards.dtype)
    deltas = rewards + gamma * next_values * not_term - values
    adv = torch.zeros_like(rewards)
    last = torch.zeros_like(rewards[0])
    for t in reversed(range(T)):
        last = deltas[t] + gamma * lam * not_done[t] * last
        adv[t] = last
    return adv, adv + values


def clipped_surrogate(ratio: torch.Tensor, adv: torch.Tensor, clip: float, weight: torch.Tensor | None = None) -> torch.Tensor:
    """PPO's policy loss: mean of max(-A r, -A clip(r, 1-eps, 1+eps)), each sample times `weight`
    when given (off-policy samples: the proximal policy's ratio to the behaviour policy)."""
    loss = torch.max(-adv * ratio, -adv * ratio.clamp(1 - clip, 1 + clip))
    return loss.mean() if weight is None else (weight * loss).mean()


class PPO:
    """Actor, critic, observation normalizer and optimizer; `update(rollout)` is one iteration."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: PPOConfig, device="cpu", init_action: torch.Tensor | None = None,
                 image_shape: tuple[int, int] | None = None, actor_state_dim: int | None = None):
        """image_shape (H, W) and actor_state_dim (how many of the observation's first values the
        actor sees beside the image) are needed by the CNN actor only."""
        self.cfg = cfg
        self.device = torch.device(device)
        self.recurrent = cfg.network.actor == "lstm"
        self.vision = cfg.network.actor == "cnn"
        if self.vision:
            if image_shape is None or actor_state_dim is None:
                raise ValueError("network.actor: cnn needs the image shape and the actor's state size")
            self.actor = VisionActor(actor_state_dim, act_dim, cfg.network, image_shape, init_action).to(self.device)
        else:
            actor_cls = RecurrentActor if self.recurrent else Actor
            self.actor = actor_cls(obs_dim, act_dim, cfg.network, init_action).to(self.device)
        self.critic = Critic(obs_dim, cfg.network).to(self.device)
        self.norm = RunningNorm(obs_dim, device=self.device)
        self.params = list(self.actor.parameters()) + list(self.critic.parameters())
        self.optimizer = torch.optim.Adam(self.params, lr=cfg.lr, eps=1e-5, weight_decay=cfg.weight_decay)
        self.lr = cfg.lr
        self.version = 0  # number of updates made; the policy version of published weights
        self._train_actor = True  # this update's (update(train_actor=...))
        # every minibatch has the same size, so one graph serves the whole run (two with lag weights)
        self._minibatch_loss = torch.compile(self._losses, dynamic=False) if cfg.compile else self._losses

    # ------------------------------------------------------------------ acting
    def distribution(self, norm_obs: torch.Tensor, images: torch.Tensor | None = None) -> torch.distributions.Normal:
        """The (feed-forward) actor's action distribution on normalized observations (and images)."""
        if self.vision:
            if images is None:
                raise TypeError("a CNN actor needs the onboard images (the env's observation: vision)")
            return self.actor.distribution(norm_obs, images.to(self.device))
        return self.actor.distribution(norm_obs)

    @torch.no_grad()
    def act(self, obs: torch.Tensor, deterministic: bool = False,
            images: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Actions (unclipped samples, or the mean) and their log-probabilities; `images`
        (uint8 [N, H, W]) for a CNN actor, ignored by the others."""
        if self.recurrent:
            raise TypeError("an LSTM actor acts with act_recurrent(obs, state, starts): it needs its state")
        dist = self.distribution(self.norm(obs.to(self.device)), images)
        a = dist.mean if deterministic else dist.sample()
        return a, dist.log_prob(a).sum(-1)

    def initial_state(self, n: int) -> LSTMState:
        """The recurrent actor's state for n fresh slots (zeros)."""
        return self.actor.initial_state(n, self.device)

    @torch.no_grad()
    def act_recurrent(self, obs: torch.Tensor, state: LSTMState, starts: torch.Tensor,
                      deterministic: bool = False) -> tuple[torch.Tensor, torch.Tensor, LSTMState]:
        """One step of the LSTM actor: obs [N, D], its state (h, c), starts [N] bool (zero the
        state first: a new episode) -> actions, log-probabilities, the state after the step."""
        mean, state = self.actor.step(self.norm(obs.to(self.device)), state, starts.to(self.device))
        dist = self.actor.distribution(mean)
        a = dist.mean if deterministic else dist.sample()
        return a, dist.log_prob(a).sum(-1), state

    # ------------------------------------------------------------------ learning
    @torch.no_grad()
    def _values(self, obs: torch.Tensor, chunk: int = 65536) -> torch.Tensor:
        flat = obs.reshape(-1, obs.shape[-1])
        out = torch.cat([self.critic(self.norm(flat[i:i + chunk])) for i in range(0, flat.shape[0], chunk)])
        return out.reshape(obs.shape[:-1])

    @torch.no_grad()
    def _logp(self, norm_obs: torch.Tensor, actions: torch.Tensor, images: torch.Tensor | None = None,
              chunk: int = 65536) -> torch.Tensor:
        if self.vision:
            chunk = 4096  # the CNN's activations, not the observations, bound the chunk
        return torch.cat([self.distribution(norm_obs[i:i + chunk], None if images is None else images[i:i + chunk])
                          .log_prob(actions[i:i + chunk]).sum(-1) for i in range(0, norm_obs.shape[0], chunk)])

    def set_progress(self, fraction: float) -> None:
        """For the linear schedule: fraction of training done, in [0, 1]."""
        if self.cfg.lr_schedule == "linear":
            self.lr = max(self.cfg.lr * (1.0 - fraction), self.cfg.lr_min)

    def update(self, r: Rollout, train_actor: bool = True) -> dict:
        """One PPO update on a rollout. train_actor=False fits the critic alone (the policy
        loss and entropy left out, the learning rate held): a warm-up for a critic that did
        not learn with its actor, as a distilled student's."""
        cfg = self.cfg
        self._train_actor = train_actor
        dev = self.device
        obs = r.obs.to(dev)
        if cfg.update_norm:
            self.norm.update(obs)

        values = self._values(obs)
        # the value of the next observation: the next row's, the last row's from last_obs
        next_obs_values = torch.cat([values[1:], self._values(r.last_obs.to(dev)[None])], 0)
        if r.trunc_t.numel():
            next_obs_values[r.trunc_t.to(dev), r.trunc_n.to(dev)] = self._values(r.trunc_obs.to(dev))
        adv, returns = compute_gae(
            r.rewards.to(dev), values, next_obs_values, r.terminated.to(dev), r.truncated.to(dev), cfg.gamma, cfg.gae_lambda
        )

        stats = {"policy_loss": 0.0, "value_loss": 0.0, "entropy": 0.0, "approx_kl": 0.0, "clip_frac": 0.0}
        if self.recurrent:
            count = self._sequence_epochs(r, self.norm(obs), adv, returns, stats)
        else:
            count = self._sample_epochs(r, obs, adv, returns, stats)
        self.version += 1
        out = {k: v / max(count, 1) for k, v in stats.items()}
        std = self.actor.log_std.detach().clamp(min=self.actor.min_log_std).exp()  # as the policy samples it
        out.update(lr=self.lr, action_std=float(std.mean()), version=self.version,
                   value_mean=float(values.mean()), return_mean=float(returns.mean()))
        return out

    def _sample_epochs(self, r: Rollout, obs: torch.Tensor, adv: torch.Tensor, returns: torch.Tensor, stats: dict) -> int:
        """The MLP actor's epochs: minibatches of shuffled single steps. Returns the step count."""
        cfg = self.cfg
        dev = self.device
        D = obs.shape[-1]
        b_obs = self.norm(obs.reshape(-1, D))
        b_act = r.actions.to(dev).reshape(-1, r.actions.shape[-1])
        b_logp = r.logp.to(dev).reshape(-1)
        b_img = None
        if self.vision:
            if r.images is None:
                raise ValueError("a CNN actor's rollout must carry the images it acted on")
            b_img = r.images.reshape(-1, *r.images.shape[2:])  # uint8; each minibatch moves its own
        b_weight = None
        if r.version < self.version:
            # Samples acted by an older policy (the cluster's max_policy_lag > 0): decoupled PPO
            # (Hilton et al. 2021). Clip against the policy as this update starts (proximal) and
            # weight each sample by its ratio to the behaviour policy. The KL that adapts the
            # learning rate is then the update's own step, not the lag's: measured from the
            # behaviour policy, it starts at the previous update's KL and starves the lr.
            b_prox = self._logp(b_obs, b_act, b_img)
            b_weight = (b_prox - b_logp).exp()
            b_logp = b_prox
        b_adv = adv.reshape(-1)
        b_ret = returns.reshape(-1)
        n = b_obs.shape[0]
        mb = min(cfg.minibatch, n)

        count = 0
        for _ in range(cfg.epochs):
            perm = torch.randperm(n, device=dev)
            for start in range(0, n - mb + 1, mb):
                idx = perm[start:start + mb]
                take = lambda x: x.index_select(0, idx)  # noqa: E731 (2-5x faster than x[idx] on CPU)
                losses = self._minibatch_loss(take(b_obs), take(b_act), take(b_logp), take(b_adv), take(b_ret),
                                              None if b_weight is None else take(b_weight),
                                              None if b_img is None else b_img[idx.to(b_img.device)])
                self._gradient_step(*losses, stats)
                count += 1
        return count

    def _losses(self, obs, act, old_logp, adv, ret, weight=None, images=None):
        """One minibatch's (policy loss, value loss, entropy, ratio, log-ratio)."""
        dist = self.distribution(obs, images)
        log_ratio = dist.log_prob(act).sum(-1) - old_logp
        ratio = log_ratio.exp()
        if self.cfg.normalize_advantages:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        pg_loss = clipped_surrogate(ratio, adv, self.cfg.clip, weight)
        v_loss = 0.5 * (self.critic(obs) - ret).pow(2).mean()
        entropy = dist.entropy().sum(-1).mean()
        return pg_loss, v_loss, entropy, ratio, log_ratio

    def _sequence_epochs(self, r: Rollout, obs: torch.Tensor, adv: torch.Tensor, returns: torch.Tensor,
                         stats: dict) -> int:
        """The LSTM actor's epochs over chunks of `bptt` steps of slot sequences, each re-run
        from the state recorded at its start (obs normalized, [T, N, D])."""
        cfg = self.cfg
        dev = self.device
        if r.hidden is None or r.starts is None:
            raise ValueError("an LSTM actor's rollout must carry hidden (its state at the start) and starts")
        T, N = obs.shape[:2]
        starts = r.starts.to(dev)
        act = r.actions.to(dev)
        b_logp = r.logp.to(dev)
        states, means = chunk_start_states(self.actor, obs, starts, (r.hidden[0].to(dev), r.hidden[1].to(dev)), cfg.bptt)
        weight = None
        if r.version < self.version:
            # decoupled PPO for lagged samples, as in _sample_epochs; the pass that recorded the
            # chunk states is the proximal policy's
            with torch.no_grad():
                prox = self.actor.distribution(means).log_prob(act).sum(-1)
            weight = (prox - b_logp).exp()
            b_logp = prox
        ch = SequenceChunks.build(T, N, cfg.bptt, states)
        mb = max(1, min(cfg.minibatch // cfg.bptt, ch.count))  # chunks per step: about `minibatch` samples

        count = 0
        for _ in range(cfg.epochs):
            perm = torch.randperm(ch.count, device=dev)
            for start in range(0, ch.count - mb + 1, mb):
                idx = perm[start:start + mb]
                valid = ch.valid[:, idx]
                m, _ = self.actor.unroll(ch.gather(obs, idx), (ch.h0[idx], ch.c0[idx]), ch.starts(starts, idx))
                dist = self.actor.distribution(m[valid])
                logp = dist.log_prob(ch.gather(act, idx)[valid]).sum(-1)
                log_ratio = logp - ch.gather(b_logp, idx)[valid]
                ratio = log_ratio.exp()
                a = ch.gather(adv, idx)[valid]
                if cfg.normalize_advantages:
                    a = (a - a.mean()) / (a.std() + 1e-8)
                w = None if weight is None else ch.gather(weight, idx)[valid]
                pg_loss = clipped_surrogate(ratio, a, cfg.clip, w)
                v_loss = 0.5 * (self.critic(ch.gather(obs, idx)[valid]) - ch.gather(returns, idx)[valid]).pow(2).mean()
                entropy = dist.entropy().sum(-1).mean()
                self._gradient_step(pg_loss, v_loss, entropy, ratio, log_ratio, stats)
                count += 1
        return count

    def _gradient_step(self, pg_loss, v_loss, entropy, ratio, log_ratio, stats: dict) -> None:
        """One optimizer step on the minibatch's losses, the adaptive lr, and the stats sums."""
        cfg = self.cfg
        loss = cfg.value_coef * v_loss
        if self._train_actor:
            loss = loss + pg_loss - cfg.entropy_coef * entropy

        for g in self.optimizer.param_groups:
            g["lr"] = self.lr
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(self.params, cfg.max_grad_norm)
        self.optimizer.step()

        with torch.no_grad():
            kl = ((ratio - 1) - log_ratio).mean().item()
            clip_frac = ((ratio - 1).abs() > cfg.clip).float().mean().item()
        if cfg.lr_schedule == "adaptive" and self._train_actor:
            # keep each step's policy change near the KL target
            if kl > 2.0 * cfg.kl_target:
                self.lr = max(self.lr / 1.5, cfg.lr_min)
            elif kl < 0.5 * cfg.kl_target:
                self.lr = min(self.lr * 1.5, cfg.lr_max)
        stats["policy_loss"] += pg_loss.item()
        stats["value_loss"] += v_loss.item()
        stats["entropy"] += entropy.item()
        stats["approx_kl"] += kl
        stats["clip_frac"] += clip_frac

    # ------------------------------------------------------------------ state
    def policy_state(self) -> dict:
        """What an actor needs to act: actor weights, normalizer statistics, version."""
        return {"actor": {k: v.detach().cpu().clone() for k, v in self.actor.state_dict().items()},
                "norm": self.norm.state_dict(), "version": self.version}

    def load_policy_state(self, d: dict) -> None:
        self.actor.load_state_dict(d["actor"])
        self.norm.load_state_dict(d["norm"])
        self.version = int(d["version"])

    def init_from(self, d: dict, source: str = "checkpoint", widen: bool = False) -> None:
        """Start from another run's networks and normalizer: fresh optimizer, version 0.

        A layer whose shape differs is an error naming it (a different network size), unless
        `widen`: then an MLP's hidden layers may be wider here than in the source, and the
        source's networks grow into them computing the same function (widen_mlp_state)."""
        require(not widen or isinstance(self.actor, Actor), "init_from_widen",
                "widens MLP actors only (not the LSTM or CNN actor)")
        for part, net in (("actor", self.actor), ("critic", self.critic)):
            mine = net.state_dict()
            theirs = d[part]
            if widen:
                theirs = widen_mlp_state(theirs, mine, f"{source}: {part}")
            for name, tensor in mine.items():
                if name not in theirs:
                    raise ValueError(f"{source}: {part} layer {name} is missing")
                if tuple(theirs[name].shape) != tuple(tensor.shape):
                    raise ValueError(f"{source}: {part} layer {name} has shape {tuple(theirs[name].shape)}, "
                                     f"this config's network has {tuple(tensor.shape)}")
            extra = sorted(set(theirs) - set(mine))
            if extra:
                raise ValueError(f"{source}: {part} layer {extra[0]} is not in this config's network")
            net.load_state_dict(theirs)
        self.norm.load_state_dict(d["norm"])

    def set_action_std(self, std: float) -> None:
        """Set the actor's action standard deviation (every action dimension)."""
        require(std > 0, "std", f"must be positive, got {std}")
        with torch.no_grad():
            self.actor.log_std.fill_(math.log(std))

    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "optimizer": self.optimizer.state_dict(), "norm": self.norm.state_dict(),
                "version": self.version, "lr": self.lr}

    def load_state_dict(self, d: dict) -> None:
        self.actor.load_state_dict(d["actor"])
        self.critic.load_state_dict(d["critic"])
        self.optimizer.load_state_dict(d["optimizer"])
        self.norm.load_state_dict(d["norm"])
        self.version = int(d["version"])
        self.lr = float(d["lr"])
