"""DAgger's pieces: fly the teacher-student mixture, label every state with the teacher's
action, keep a bounded aggregated dataset, regress the student's mean action on it.

The teacher is a state policy (the 40-value observation), the student the CNN actor (the
onboard image beside the observation's first values); both read the same env, so a visited
state is labelled by the teacher exactly as the student saw it. Images stay uint8 in the
dataset; a minibatch turns its own into floats inside the actor.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.rl.ppo import PPO
from agileflight.training.config import DAggerConfig
from agileflight.training.rollout import EpisodeStats


@dataclass
class Samples:
    images: torch.Tensor  # [M, H, W] uint8: what the student saw
    obs: torch.Tensor  # [M, D] raw observations (normalized by the student when it learns)
    labels: torch.Tensor  # [M, A] the teacher's deterministic actions, clamped to [-1, 1]

    def __len__(self) -> int:
        return self.labels.shape[0]


class Replay:
    """The aggregated dataset, bounded: a ring of the last `capacity` samples (whole iterations
    when the capacity is a multiple of an iteration's samples), allocated on the first add."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = capacity
        self.size = 0
        self._next = 0
        self._data: Samples | None = None

    def __len__(self) -> int:
        return self.size

    def add(self, s: Samples) -> None:
        if self._data is None:
            empty = lambda x: torch.empty(self.capacity, *x.shape[1:], dtype=x.dtype)  # noqa: E731
            self._data = Samples(empty(s.images), empty(s.obs), empty(s.labels))
        m = len(s)
        if m > self.capacity:  # only the newest fit
            s, m = Samples(s.images[-self.capacity:], s.obs[-self.capacity:], s.labels[-self.capacity:]), self.capacity
        rows = (self._next + torch.arange(m)) % self.capacity
        self._data.images[rows], self._data.obs[rows], self._data.labels[rows] = s.images, s.obs, s.labels
        self._next = (self._next + m) % self.capacity
        self.size = min(self.size + m, self.capacity)

    def gather(self, idx: torch.Tensor) -> Samples:
        d = self._data
        return Samples(d.images[idx], d.obs[idx], d.labels[idx])

    def sample(self, n: int, gen: torch.Generator) -> Samples:
        return self.gather(torch.randint(self.size, (n,), generator=gen))


@torch.no_grad()
def fly_mixture(env: RacingEnv, student: PPO, teacher: PPO, obs: torch.Tensor, steps: int, beta: float,
                gen: torch.Generator, stats: EpisodeStats,
                teacher_env: EnvConfig | None = None) -> tuple[Samples, torch.Tensor, torch.Tensor, float]:
    """`steps` steps of every slot, each slot and step flying the teacher's action with
    probability beta and the student's otherwise (both deterministic). The teacher sees the
    state observation as an env of `teacher_env` gives it (None: the student's own, `obs`).
    Returns the labelled samples, the observation after the last step, the rewards [T, N]
    (for the task set) and the share of steps the student flew."""
    if env.image is None:
        raise ValueError("the student needs the onboard images: env.observation must be vision")
    n = obs.shape[0]
    images = torch.empty(steps, *env.image.shape, dtype=torch.uint8)
    buf_obs = torch.empty(steps, n, obs.shape[1])
    labels = torch.empty(steps, n, 4)
    rewards = torch.empty(steps, n)
    flown_by_student = 0
    for t in range(steps):
        seen = obs if teacher_env is None else env.state_observation_as(teacher_env)
        label, _ = teacher.act(seen, deterministic=True)
        own, _ = student.act(obs, deterministic=True, images=env.image)
        use_teacher = (torch.rand(n, generator=gen) < beta).to(label.device)
        images[t], buf_obs[t] = env.image.cpu(), obs.cpu()
        # the env flies actions clamped to [-1, 1]: beyond that the teacher's mean says nothing
        labels[t] = label.clamp(-1.0, 1.0).cpu()
        flown_by_student += int((~use_teacher).sum())
        obs, r, term, _, info = env.step(torch.where(use_teacher[:, None], label, own))
        rewards[t] = r.cpu()
        stats.add(info, term)
    samples = Samples(images.reshape(-1, *images.shape[2:]), buf_obs.reshape(steps * n, -1), labels.reshape(steps * n, 4))
    return samples, obs, rewards, flown_by_student / (steps * n)


def _mean_action(student: PPO, s: Samples) -> torch.Tensor:
    dev = student.device
    mean, _ = student.actor(student.norm(s.obs.to(dev)), s.images.to(dev))
    return mean


@torch.no_grad()
def imitation_loss(student: PPO, s: Samples, chunk: int = 2048) -> float:
    """Mean squared error of the student's mean action against the labels, over all of `s`."""
    total = 0.0
    for i in range(0, len(s), chunk):
        part = Samples(s.images[i:i + chunk], s.obs[i:i + chunk], s.labels[i:i + chunk])
        total += float((_mean_action(student, part) - part.labels.to(student.device)).pow(2).sum())
    return total / max(len(s) * s.labels.shape[1], 1)


def regress(student: PPO, replay: Replay, cfg: DAggerConfig, gen: torch.Generator, lr: float | None = None) -> float:
    """`gradient_steps` Adam steps of the MSE on the mean action at rate `lr` (None: cfg.lr),
    minibatches drawn uniformly from the dataset; returns the mean minibatch loss. The
    student's own optimizer takes the steps (its critic gets no gradient), so that its
    checkpoint is a training checkpoint."""
    lr = cfg.lr if lr is None else lr
    actor_params = list(student.actor.parameters())
    for g in student.optimizer.param_groups:
        g["lr"] = lr
    total = 0.0
    for _ in range(cfg.gradient_steps):
        batch = replay.sample(min(cfg.minibatch, len(replay)), gen)
        with torch.autocast(student.device.type, dtype=torch.bfloat16, enabled=cfg.bf16):
            mean = _mean_action(student, batch)
        loss = (mean.float() - batch.labels.to(student.device)).pow(2).mean()
        student.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        nn.utils.clip_grad_norm_(actor_params, cfg.max_grad_norm)
        student.optimizer.step()
        total += float(loss.detach())
    student.lr = lr
    return total / cfg.gradient_steps
