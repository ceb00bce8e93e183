"""DAgger's pieces: fly the teacher-student mixture, label every state with the teacher's
action, keep a bounded aggregated dataset, regress the student's mean action on it.

The teacher is a state policy (the 40-value observation), the student the CNN actor (the
onboard image beside the observation's first values); both read the same env, so a visited
state is labelled by the teacher exactly as the student saw it. Images stay uint8 in the
dataset; a minibatch turns its own into floats inside the actor.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import nn

from agileflight.envs.observation import ACTION_DIM, PROPRIO_DIM
from agileflight.envs.racing import EnvConfig, RacingEnv
from agileflight.rl.ppo import PPO
from agileflight.training.config import DAggerConfig
from agileflight.training.rollout import EpisodeStats


@dataclass
class Samples:
    images: torch.Tensor  # [M, H, W] uint8: what the student saw
    obs: torch.Tensor  # [M, D] raw observations (normalized by the student when it learns)
    labels: torch.Tensor  # [M, A] the teacher's deterministic actions, clamped to [-1, 1]
    teacher_obs: torch.Tensor  # [M, Dt] the state observation the teacher labelled (raw)

    def __len__(self) -> int:
        return self.labels.shape[0]

    def tensors(self) -> list[torch.Tensor]:
        """Every field, in declaration order (the constructor's)."""
        return [getattr(self, f.name) for f in fields(self)]

    def select(self, idx: torch.Tensor | slice) -> "Samples":
        return Samples(*(x[idx] for x in self.tensors()))

    @staticmethod
    def cat(parts: list["Samples"]) -> "Samples":
        return Samples(*(torch.cat(xs) for xs in zip(*(p.tensors() for p in parts))))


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
            self._data = Samples(*(torch.empty(self.capacity, *x.shape[1:], dtype=x.dtype) for x in s.tensors()))
        m = len(s)
        if m > self.capacity:  # only the newest fit
            s, m = s.select(slice(-self.capacity, None)), self.capacity
        rows = (self._next + torch.arange(m)) % self.capacity
        for kept, new in zip(self._data.tensors(), s.tensors()):
            kept[rows] = new
        self._next = (self._next + m) % self.capacity
        self.size = min(self.size + m, self.capacity)

    def gather(self, idx: torch.Tensor) -> Samples:
        return self._data.select(idx)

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
    buf_seen = torch.empty(steps, n, teacher.norm.mean.shape[0])  # what the teacher saw
    labels = torch.empty(steps, n, 4)
    rewards = torch.empty(steps, n)
    flown_by_student = 0
    for t in range(steps):
        seen = obs if teacher_env is None else env.state_observation_as(teacher_env)
        label, _ = teacher.act(seen, deterministic=True)
        own, _ = student.act(obs, deterministic=True, images=env.image)
        use_teacher = (torch.rand(n, generator=gen) < beta).to(label.device)
        images[t], buf_obs[t], buf_seen[t] = env.image.cpu(), obs.cpu(), seen.cpu()
        # the env flies actions clamped to [-1, 1]: beyond that the teacher's mean says nothing
        labels[t] = label.clamp(-1.0, 1.0).cpu()
        flown_by_student += int((~use_teacher).sum())
        obs, r, term, _, info = env.step(torch.where(use_teacher[:, None], label, own))
        rewards[t] = r.cpu()
        stats.add(info, term)
    samples = Samples(images.reshape(-1, *images.shape[2:]), buf_obs.reshape(steps * n, -1), labels.reshape(steps * n, 4),
                      buf_seen.reshape(steps * n, -1))
    return samples, obs, rewards, flown_by_student / (steps * n)


class GateProbe:
    """An auxiliary task for the student's encoder: a linear head from its image embedding to
    the teacher's view of the gates ahead (the teacher's normalized observation past
    [R~, v, w, previous action]: the corner vectors of the next gates), regressed beside the
    actions with weight `weight`. Without it the student's embedding carries little of the
    gate geometry that the teacher acts on (docs/vision.md). The head is the distillation's
    own: checkpoints keep it for --resume, the student's networks do not include it."""

    def __init__(self, teacher: PPO, embedding: int, weight: float, lr: float):
        self.teacher_norm = teacher.norm
        self.offset = PROPRIO_DIM + ACTION_DIM
        self.head = nn.Linear(embedding, teacher.norm.mean.shape[0] - self.offset).to(teacher.device)
        self.optimizer = torch.optim.Adam(self.head.parameters(), lr=lr)
        self.weight = weight

    def target(self, teacher_obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            return self.teacher_norm(teacher_obs.to(self.head.weight.device)).float()[:, self.offset:]

    def loss(self, embedding: torch.Tensor, teacher_obs: torch.Tensor) -> torch.Tensor:
        return (self.head(embedding).float() - self.target(teacher_obs)).pow(2).mean()

    def state_dict(self) -> dict:
        return {"head": self.head.state_dict(), "optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.head.load_state_dict(state["head"])
        self.optimizer.load_state_dict(state["optimizer"])


def _embed_and_mean(student: PPO, s: Samples) -> tuple[torch.Tensor, torch.Tensor]:
    dev = student.device
    emb = student.actor.embed(s.images.to(dev))
    return emb, student.actor.mean_from(emb, student.norm(s.obs.to(dev)))


def _mean_action(student: PPO, s: Samples) -> torch.Tensor:
    return _embed_and_mean(student, s)[1]


@torch.no_grad()
def imitation_loss(student: PPO, s: Samples, chunk: int = 2048) -> float:
    """Mean squared error of the student's mean action against the labels, over all of `s`."""
    total = 0.0
    for i in range(0, len(s), chunk):
        part = s.select(slice(i, i + chunk))
        total += float((_mean_action(student, part) - part.labels.to(student.device)).pow(2).sum())
    return total / max(len(s) * s.labels.shape[1], 1)


def regress(student: PPO, replay: Replay, cfg: DAggerConfig, gen: torch.Generator, lr: float | None = None,
            probe: GateProbe | None = None, probe_only: bool = False) -> dict:
    """`gradient_steps` Adam steps of the MSE on the mean action at rate `lr` (None: cfg.lr),
    minibatches drawn uniformly from the dataset, plus the probe's weighted loss where there is
    one; returns the mean minibatch losses ({"train_loss", and "probe_loss" with a probe}). The
    student's own optimizer takes the steps (its critic gets no gradient), so that its
    checkpoint is a training checkpoint. `probe_only` (encoder pretraining): the steps descend
    the probe's loss alone, unweighted; the action head gets no gradient, "train_loss" is still
    reported."""
    if probe_only and probe is None:
        raise ValueError("regress: probe_only needs a probe")
    lr = cfg.lr if lr is None else lr
    actor_params = list(student.actor.parameters())
    optimizers = [student.optimizer] + ([probe.optimizer] if probe is not None else [])
    for opt in optimizers:
        for g in opt.param_groups:
            g["lr"] = lr
    total, total_probe = 0.0, 0.0
    for _ in range(cfg.gradient_steps):
        batch = replay.sample(min(cfg.minibatch, len(replay)), gen)
        with torch.autocast(student.device.type, dtype=torch.bfloat16, enabled=cfg.bf16):
            emb, mean = _embed_and_mean(student, batch)
            probe_loss = probe.loss(emb, batch.teacher_obs) if probe is not None else None
        loss = (mean.float() - batch.labels.to(student.device)).pow(2).mean()
        for opt in optimizers:
            opt.zero_grad(set_to_none=True)
        if probe_only:
            probe_loss.backward()
        else:
            (loss if probe_loss is None else loss + probe.weight * probe_loss).backward()
        nn.utils.clip_grad_norm_(actor_params, cfg.max_grad_norm)
        for opt in optimizers:
            opt.step()
        total += float(loss.detach())
        total_probe += 0.0 if probe_loss is None else float(probe_loss.detach())
    student.lr = lr
    out = {"train_loss": total / cfg.gradient_steps}
    if probe is not None:
        out["probe_loss"] = total_probe / cfg.gradient_steps
    return out
