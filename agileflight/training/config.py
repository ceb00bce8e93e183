"""The configs of a training run: what to train on, how, and how to pick checkpoints."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from agileflight.config import ConfigError, apply_overrides, from_dict, load, load_config_data, require
from agileflight.curriculum.eap import EaPConfig
from agileflight.curriculum.flatness import SwitchingConfig
from agileflight.curriculum.replay import ReplayConfig
from agileflight.envs.racing import EnvConfig
from agileflight.rl.networks import NetworkConfig
from agileflight.rl.ppo import PPOConfig


@dataclass
class TasksConfig:
    """Which tracks the slots fly.

    Fixed tracks (the single-track baseline): `tracks` lists names, files or folders; slot i
    flies tracks[i % len]. Generated tracks (the generalist): `generator` is a kind of
    agileflight/tracks/generate.py (spline, spline_wide, uniform, elements, ...) or `mix`,
    which draws each track from the kinds of `mix` with those weights; the task set draws new
    ones as `switching` decides, never from either test set.
    """

    tracks: list[str] = field(default_factory=list)
    generator: str = ""  # "" (fixed tracks) | a generator kind | mix
    mix: dict = field(default_factory=dict)  # kind -> weight, with generator: mix
    generator_config: str = ""  # YAML of the generator; default configs/tracks/generator.yaml
    # kind -> {field: value}: a generator section's fields changed for this run only, so that an
    # experiment widens a kind without changing the YAML that other runs and the test sets read
    generator_overrides: dict = field(default_factory=dict)
    pool_size: int = 64  # tracks kept ready by the background generator
    seed: int = 0  # first generator seed (training stream)
    testset_seed: int = 0  # the test set whose tracks are never drawn
    switching: SwitchingConfig = field(default_factory=lambda: SwitchingConfig(rule="never"))
    # failed-track replay (off at p = 0, the paper): tracks switched out while the policy still
    # crashed on them come back (agileflight/curriculum/replay.py)
    replay: ReplayConfig = field(default_factory=ReplayConfig)
    # the forgetting experiment: every slot flies sequence[0] for sequence_steps env-steps, then sequence[1], ...
    sequence: list[str] = field(default_factory=list)
    sequence_steps: int = 0
    # Environment as Policy (the EaP baseline): a second policy moves the gates of `tracks`
    eap: EaPConfig | None = None

    def __post_init__(self) -> None:
        require(sum(map(bool, (self.tracks, self.generator, self.sequence))) == 1, "tasks",
                "give exactly one of tracks (fixed), generator (generated) or sequence (one track after another)")
        require(not self.sequence or self.sequence_steps > 0, "tasks.sequence_steps",
                "must be > 0 with a sequence: env-steps on each track")
        require(self.eap is None or bool(self.tracks), "tasks.eap", "EaP moves the gates of `tracks`: give them")
        from agileflight.tracks.generate import KINDS

        require(self.generator in ("", "mix", *KINDS), "tasks.generator",
                f"unknown {self.generator!r} (known: mix, {', '.join(KINDS)})")
        require((self.generator == "mix") == bool(self.mix), "tasks.mix",
                "give mix weights exactly when generator is mix")
        for kind, w in self.mix.items():
            require(kind in KINDS, f"tasks.mix.{kind}", f"unknown generator (known: {', '.join(KINDS)})")
            require(isinstance(w, (int, float)) and w >= 0, f"tasks.mix.{kind}", "weight must be a number >= 0")
        drawn = set(self.mix) if self.generator == "mix" else {self.generator}
        for kind, fields in self.generator_overrides.items():
            require(kind in drawn, f"tasks.generator_overrides.{kind}",
                    f"not a generator this run draws from (it draws: {', '.join(sorted(drawn - {''})) or 'none'})")
            require(isinstance(fields, dict), f"tasks.generator_overrides.{kind}", "expected a mapping field: value")
        require(self.replay.p == 0 or bool(self.generator), "tasks.replay.p",
                "replay brings back generated tracks: it needs a generator")


@dataclass
class ValidationConfig:
    """Checkpoint selection on a validation set of its own seed stream (never a test track):
    every `every` iterations, `runs` runs of `steps` on each track of
    `testset.build_validation_set(seed)`, in-family and out-of-family; the best mean of the
    two parts' S_pw is kept as best_val.pt."""

    every: int = 0  # iterations; 0 = off
    tracks: list[str] = field(default_factory=list)  # instead of the validation set: these tracks, each logged
    runs: int = 4
    steps: int = 1000
    seed: int = 0
    # times the default set (8 spline + 8 out-of-family tracks): success is mostly decided per
    # track, so more tracks, not more runs, make picks among close checkpoints less noisy
    scale: int = 1

    def __post_init__(self) -> None:
        require(self.every >= 0, "validation.every", "must be >= 0 (0 = off)")
        require(self.runs >= 1 and self.steps >= 1, "validation.runs", "runs and steps must be >= 1")
        require(isinstance(self.scale, int) and self.scale >= 1, "validation.scale", "must be an integer >= 1")


@dataclass
class TrainConfig:
    run: str = "run"  # runs/<run>/ holds config, metrics, checkpoints
    seed: int = 0
    device: str = "cpu"
    threads: int = 0  # torch threads; 0 = all cores
    num_envs: int = 1024  # slots (drones) stepped together
    rollout_steps: int = 100  # steps per slot per iteration
    total_env_steps: int = 50_000_000
    checkpoint_every: int = 25  # iterations
    keep_checkpoints: int = 3
    snapshot_every: int = 0  # env-steps; a permanent checkpoints/step_<N>M.pt each time (0 = off)
    init_from: str = ""  # a checkpoint whose networks and normalizer start this run (fine-tuning)
    # > 0: the action std the run starts with after init_from (a distilled student's std was
    # never trained: it is its network's init_std); 0: the source's
    init_from_std: float = 0.0
    # true: this config's MLPs may have wider hidden layers than init_from's; the source grows
    # into them computing the same function, and the new units learn from there
    init_from_widen: bool = False
    # iterations at the start in which only the critic learns (the actor held): after init_from
    # from a distilled student, whose critic never learned, advantages from an untrained critic
    # would move a policy that flies
    critic_warmup: int = 0
    log_every_s: float = 10.0
    tensorboard: bool = True  # event files beside metrics.jsonl when the tensorboard extra is installed
    env: EnvConfig = field(default_factory=EnvConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    tasks: TasksConfig = field(default_factory=lambda: TasksConfig(tracks=["splits"]))
    validation: ValidationConfig = field(default_factory=ValidationConfig)

    def __post_init__(self) -> None:
        require(self.num_envs > 0, "num_envs", "must be positive")
        require(self.rollout_steps > 0, "rollout_steps", "must be positive")
        require(self.total_env_steps > 0, "total_env_steps", "must be positive")
        require(self.init_from_std >= 0, "init_from_std", f"must be >= 0 (0: the source's), got {self.init_from_std}")
        require(not self.init_from_widen or bool(self.init_from), "init_from_widen", "needs init_from")
        require(self.critic_warmup >= 0, "critic_warmup", f"must be >= 0, got {self.critic_warmup}")
        check_observation(self.env, self.ppo)


def check_observation(env: EnvConfig, ppo: PPOConfig) -> None:
    """The CNN actor needs the env's images, and only it uses them (rendering costs)."""
    require((ppo.network.actor == "cnn") == (env.observation == "vision"), "env.observation",
            f"network.actor {ppo.network.actor!r} goes with env.observation "
            f"{'vision' if ppo.network.actor == 'cnn' else 'state'}, got {env.observation!r}")


def load_train_config(path: str | Path, overrides: list[str] | None = None) -> TrainConfig:
    """The TrainConfig of a YAML file (with `extends` and `key=value` overrides), read strictly.

    A top-level `cluster:` section is accepted and ignored, unread and unchecked, and so are
    `cluster.*` overrides: it belongs to the cluster, whose loader reads the same file
    strictly (`agileflight.cluster.run_config.load_cluster_run_config`: a ClusterRunConfig is
    this TrainConfig plus that section), so that one YAML serves both `agileflight train`
    and `make up`.
    """
    data = load_config_data(path)
    apply_overrides(data, overrides or [])
    data.pop("cluster", None)
    try:
        return from_dict(TrainConfig, data)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


@dataclass
class DAggerConfig:
    """How the student learns from the teacher (DAgger, Ross et al. 2011).

    Iteration i flies the mixture beta_i teacher + (1 - beta_i) student, drawn per slot and
    step, with beta_i = max(beta_min, beta_start beta_decay^i) (the paper of DAgger's
    beta_i = p^i); the teacher labels every visited state with its deterministic action; the
    student regresses its mean action on the last `replay_iterations` iterations' samples.
    """

    beta_start: float = 1.0  # the first iteration flies the teacher only: states the student should reach
    beta_decay: float = 0.5
    beta_min: float = 0.0
    replay_iterations: int = 4  # the aggregated dataset, bounded: 128 slots x 100 steps is 90 MB of images each
    gradient_steps: int = 100  # minibatches per iteration, drawn uniformly from the dataset
    minibatch: int = 512
    lr: float = 3e-4
    # None: lr throughout; else lr falls linearly to lr_final over the run's env-steps: the
    # student's quality swings from one iteration to the next at a constant rate
    lr_final: float | None = None
    max_grad_norm: float = 1.0
    # > 0: the student's image embedding also regresses the teacher's normalized gate vectors
    # through a linear head (dagger.GateProbe), with this weight beside the action loss
    probe_weight: float = 0.0
    # > 0: the first `pretrain_iterations` iterations fly the teacher alone (beta = 1) and
    # regress only the gate probe (encoder and probe head, no action loss), so that the encoder
    # learns where the gates are before the student learns to act; the beta schedule starts
    # after them. The probe exists for them even at probe_weight 0 (then it stops there)
    pretrain_iterations: int = 0
    pretrain_lr: float = 1e-3  # the probe's rate while pretraining (then: lr's schedule)
    # the regression's forward and backward in bfloat16 (torch.autocast; the weights, the
    # optimizer and the loss stay float32): 1.5-2x faster on CPUs with AMX or AVX-512 BF16
    bf16: bool = False

    def __post_init__(self) -> None:
        for name in ("beta_start", "beta_decay", "beta_min"):
            require(0.0 <= getattr(self, name) <= 1.0, f"dagger.{name}", "must be in [0, 1]")
        require(self.replay_iterations >= 1, "dagger.replay_iterations", "must be >= 1")
        require(self.gradient_steps >= 1 and self.minibatch >= 1, "dagger.gradient_steps", "steps and minibatch must be >= 1")
        require(self.lr > 0, "dagger.lr", "must be positive")
        require(self.probe_weight >= 0, "dagger.probe_weight", "must be >= 0 (0: no gate probe)")
        require(self.pretrain_iterations >= 0, "dagger.pretrain_iterations", "must be >= 0 (0: no encoder pretraining)")
        require(self.pretrain_lr > 0, "dagger.pretrain_lr", "must be positive")
        require(self.lr_final is None or 0 <= self.lr_final <= self.lr, "dagger.lr_final", "must be in [0, lr] (or null)")

    def beta(self, iteration: int) -> float:
        """The teacher's share of the flown actions in iteration `iteration` (0-based)."""
        if self.pretraining(iteration):
            return 1.0
        return max(self.beta_min, self.beta_start * self.beta_decay ** (iteration - self.pretrain_iterations))

    def pretraining(self, iteration: int) -> bool:
        """Whether iteration `iteration` (0-based) trains the encoder on the gate probe alone."""
        return iteration < self.pretrain_iterations

    def lr_at(self, progress: float) -> float:
        """The regression's learning rate at `progress` (env-steps done / total, in [0, 1])."""
        if self.lr_final is None:
            return self.lr
        return self.lr + (self.lr_final - self.lr) * min(max(progress, 0.0), 1.0)


@dataclass
class DistillConfig:
    """A teacher-student distillation run (`agileflight distill`): a state teacher's actions
    taught to a vision student by DAgger. `env` and `ppo` are the student's (env.observation:
    vision, ppo.network.actor: cnn), so that its checkpoints read as training checkpoints
    (agileflight eval, train --init-from); `tasks` draws the tracks as training does."""

    run: str = "distill"
    teacher: str = ""  # the teacher's checkpoint (a state policy); --teacher sets it
    seed: int = 0
    device: str = "cpu"
    threads: int = 0  # torch threads; 0 = all cores
    num_envs: int = 128
    rollout_steps: int = 100  # steps per slot per DAgger iteration
    total_env_steps: int = 10_000_000
    checkpoint_every: int = 5  # iterations
    keep_checkpoints: int = 3
    log_every_s: float = 10.0
    env: EnvConfig = field(default_factory=lambda: EnvConfig(observation="vision"))
    ppo: PPOConfig = field(default_factory=lambda: PPOConfig(network=NetworkConfig(actor="cnn")))
    dagger: DAggerConfig = field(default_factory=DAggerConfig)
    tasks: TasksConfig = field(default_factory=lambda: TasksConfig(tracks=["splits"]))
    validation: ValidationConfig = field(default_factory=ValidationConfig)  # the student flies it; best_val.pt

    def __post_init__(self) -> None:
        require(self.num_envs > 0, "num_envs", "must be positive")
        require(self.rollout_steps > 0, "rollout_steps", "must be positive")
        require(self.total_env_steps > 0, "total_env_steps", "must be positive")
        require(self.ppo.network.actor == "cnn", "ppo.network.actor", "the student of a distillation is the CNN actor: cnn")
        check_observation(self.env, self.ppo)
        require(not self.tasks.sequence and self.tasks.eap is None, "tasks",
                "distillation flies fixed or generated tracks (no sequence, no EaP)")
        require(self.tasks.replay.p == 0, "tasks.replay.p", "failed-track replay is a training option (train), not distill's")


def load_distill_config(path: str | Path, overrides: list[str] | None = None) -> DistillConfig:
    return load(DistillConfig, path, overrides)
