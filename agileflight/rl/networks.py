"""Actor and critic networks: an MLP Gaussian policy over [-1, 1]^4 and an MLP value function.

`actor: lstm` swaps the actor for agileflight/rl/recurrent.py's `RecurrentActor` (the paper's
LSTM appendix), `actor: cnn` for agileflight/rl/vision.py's `VisionActor` (the paper's vision
agent: image -> CNN embedding, beside a few state values); the critic stays this MLP on the
full state observation either way."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch
from torch import nn

from agileflight.config import require


@dataclass
class NetworkConfig:
    actor_hidden: list[int] = field(default_factory=lambda: [128, 128])
    critic_hidden: list[int] = field(default_factory=lambda: [128, 128])
    activation: str = "tanh"  # tanh | elu | relu
    init_std: float = 0.5  # initial action standard deviation
    min_std: float = 0.0  # floor on the action standard deviation (0: none)
    actor: str = "mlp"  # mlp | lstm (obs -> LSTM -> MLP head of actor_hidden -> mean) | cnn (image + state)
    lstm_hidden: int = 128  # LSTM state size, with actor: lstm
    # with actor: cnn, three convolutions (ReLU) -> `embedding` values; the defaults are the
    # DQN encoder's kernels and strides (84 -> 20 -> 9 -> 7 pixels), which suit 84 x 84 images
    cnn_channels: list[int] = field(default_factory=lambda: [16, 32, 32])
    cnn_kernels: list[int] = field(default_factory=lambda: [8, 4, 3])
    cnn_strides: list[int] = field(default_factory=lambda: [4, 2, 1])
    embedding: int = 128  # the paper's 128-value image embedding
    # with actor: cnn, the embedding also sees where each last-layer channel peaks (a spatial
    # soft-argmax, x and y in [-1, 1], and the channel's mean): keypoints locate a gate's edges
    # between the cells of the 7 x 7 map, where the flattened map only says which cells fire
    cnn_keypoints: bool = False
    # with actor: cnn, the actor also sees its previous action beside [R~, v, w] (the paper's
    # vision actor does not list it; a distilled student needs it: the state teacher's action
    # follows its own previous one, which the image does not show)
    cnn_previous_action: bool = False
    # the MLP and CNN layers in bfloat16 (torch.autocast): weights, optimizer, log-probabilities
    # and losses stay float32, and acting, the update and evaluation all run the same network,
    # so the policy that acts is the one optimized. On CPUs with AMX or AVX-512 BF16.
    bf16: bool = False

    def __post_init__(self) -> None:
        require(self.actor in ("mlp", "lstm", "cnn"), "actor", f"unknown {self.actor!r} (known: mlp, lstm, cnn)")
        require(self.lstm_hidden > 0, "lstm_hidden", "must be positive")
        require(len(self.cnn_channels) == len(self.cnn_kernels) == len(self.cnn_strides) >= 1,
                "cnn_channels/cnn_kernels/cnn_strides", "need one value per convolution, as many of each")
        require(all(v > 0 for v in self.cnn_channels + self.cnn_kernels + self.cnn_strides),
                "cnn_channels/cnn_kernels/cnn_strides", "must be positive")
        require(self.embedding > 0, "embedding", "must be positive")
        require(not (self.bf16 and self.actor == "lstm"), "bf16", "is for the mlp and cnn actors (the LSTM stays float32)")
        require(self.activation in ("tanh", "elu", "relu"), "activation", f"unknown {self.activation!r}")
        require(self.init_std > 0, "init_std", "must be positive")
        require(all(h > 0 for h in self.actor_hidden + self.critic_hidden), "actor_hidden/critic_hidden", "sizes must be positive")


def _act(name: str) -> nn.Module:
    return {"tanh": nn.Tanh, "elu": nn.ELU, "relu": nn.ReLU}[name]()


def mlp(inp: int, hidden: list[int], out: int, activation: str, out_gain: float) -> nn.Sequential:
    layers, d = [], inp
    for h in hidden:
        lin = nn.Linear(d, h)
        nn.init.orthogonal_(lin.weight, math.sqrt(2))
        nn.init.zeros_(lin.bias)
        layers += [lin, _act(activation)]
        d = h
    last = nn.Linear(d, out)
    nn.init.orthogonal_(last.weight, out_gain)
    nn.init.zeros_(last.bias)
    layers.append(last)
    return nn.Sequential(*layers)


def bf16_slow_here(device: str | torch.device) -> bool:
    """True where bfloat16 layers have no native kernels: a CPU without AVX-512 BF16 or AMX, where
    oneDNN emulates them and a training loop in bfloat16 ran at 0.15x its float32 env-steps/s
    (docs/benchmarks.md). CUDA and CPUs with those instructions are fast."""
    if torch.device(device).type != "cpu":
        return False
    try:
        return not torch.ops.mkldnn._is_mkldnn_bf16_supported()
    except (AttributeError, RuntimeError):  # a torch build without oneDNN: no fast path either
        return True


def bf16_warning(device: str | torch.device, setting: str) -> str:
    """A line for the user when `setting` (true) asks for bfloat16 where it is slow, else ''."""
    if not bf16_slow_here(device):
        return ""
    return (f"warning: {setting}: true, but this CPU has no native bfloat16 (AVX-512 BF16 or AMX): "
            f"the layers run emulated, several times slower than float32; set {setting}=false here")


def run_net(net: nn.Module, x: torch.Tensor, bf16: bool) -> torch.Tensor:
    """net(x), its layers in bfloat16 when asked; the result is float32 either way."""
    if not bf16:
        return net(x)
    with torch.autocast(x.device.type, dtype=torch.bfloat16):
        return net(x).float()


def widen_mlp_state(theirs: dict, mine: dict, what: str) -> dict:
    """`theirs`, an MLP's state dict, with each linear layer grown to the shape it has in `mine`
    (a fresh network of the same depth) so that it computes exactly the same function
    (Net2WiderNet with zero fan-out): an old unit keeps its weights and takes nothing from a
    new unit; a new unit keeps its fresh weights in and sends nothing on, until training moves
    its outgoing weights. Only hidden sizes may grow; every other tensor passes as it is, for
    PPO.init_from to check names and shapes."""
    layers = [k[: -len(".weight")] for k, v in mine.items() if k.endswith(".weight") and v.dim() == 2]
    out = dict(theirs)
    for k, fresh in mine.items():
        old, layer = theirs.get(k), k.rsplit(".", 1)[0]
        if old is None or old.shape == fresh.shape or layer not in layers or old.dim() != fresh.dim():
            continue
        i = layers.index(layer)
        fixed = [i == len(layers) - 1, i == 0]  # rows: the action/value; columns: the observation
        if any(n < o or (f and n != o) for n, o, f in zip(fresh.shape, old.shape, fixed)):
            raise ValueError(f"{what} layer {k} has shape {tuple(old.shape)}, this config's network has "
                             f"{tuple(fresh.shape)}: only hidden layers can grow, none can shrink")
        w = fresh.clone()
        if old.dim() == 1:
            w[: old.shape[0]] = old
        else:
            w[: old.shape[0], : old.shape[1]] = old
            w[: old.shape[0], old.shape[1]:] = 0.0  # old units ignore the new ones
        out[k] = w
    return out


class Actor(nn.Module):
    """Gaussian policy with a state-independent log std; the mean starts at `init_action`."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: NetworkConfig, init_action: torch.Tensor | None = None):
        super().__init__()
        self.net = mlp(obs_dim, cfg.actor_hidden, act_dim, cfg.activation, 0.01)
        self.bf16 = cfg.bf16
        if init_action is not None:
            # e.g. hover thrust: without it the drone climbs out of the arena at every start
            with torch.no_grad():
                self.net[-1].bias.copy_(init_action)
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(cfg.init_std)))
        self.min_log_std = math.log(cfg.min_std) if cfg.min_std > 0 else -20.0

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return run_net(self.net, obs, self.bf16), self.log_std.clamp(min=self.min_log_std).expand(obs.shape[0], -1)

    def distribution(self, obs: torch.Tensor) -> torch.distributions.Normal:
        mean, log_std = self(obs)
        return torch.distributions.Normal(mean, log_std.exp())


class Critic(nn.Module):
    def __init__(self, obs_dim: int, cfg: NetworkConfig):
        super().__init__()
        self.net = mlp(obs_dim, cfg.critic_hidden, 1, cfg.activation, 1.0)
        self.bf16 = cfg.bf16

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return run_net(self.net, obs, self.bf16).squeeze(-1)
