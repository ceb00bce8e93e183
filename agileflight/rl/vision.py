"""The vision agent's actor: onboard image -> CNN embedding, beside a few state values -> action.

The paper's vision-based actor (section "Policy Learning: From State to Vision"): an 84 x 84
image through a three-layer CNN into a 128-value embedding o_embed, and the policy network on
[o_embed, R~, v, w]; its critic keeps the full state (agileflight/rl/networks.py's Critic).
Which observation values are R~, v, w is the environment's business: the actor is told how
many of the (normalized) observation's first values it sees, `state_dim`.

Images arrive as uint8 [B, H, W] and become floats in [0, 1] only here, so that rollout
buffers and datasets keep one byte per pixel.
"""
from __future__ import annotations

import math

import torch
from torch import nn

from agileflight.rl.networks import NetworkConfig, mlp, run_net


class Keypoints(nn.Module):
    """[B, C, H, W] -> [B, C * H * W + 3 C]: the flattened map, and per channel its spatial
    soft-argmax (the softmax-weighted mean pixel position, x and y in [-1, 1]; Levine et al.
    2016, "End-to-end training of deep visuomotor policies") and its mean activation, which
    says whether the feature is in view at all. The softmax's temperature is learned."""

    def __init__(self, height: int, width: int):
        super().__init__()
        ys, xs = torch.meshgrid(torch.linspace(-1.0, 1.0, height), torch.linspace(-1.0, 1.0, width), indexing="ij")
        self.register_buffer("xs", xs.reshape(-1), persistent=False)
        self.register_buffer("ys", ys.reshape(-1), persistent=False)
        self.log_temperature = nn.Parameter(torch.zeros(()))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        f = x.flatten(2)  # [B, C, H*W]
        p = torch.softmax(f / self.log_temperature.exp(), -1)
        return torch.cat([f.flatten(1), p @ self.xs, p @ self.ys, f.mean(-1)], -1)


def encoder(cfg: NetworkConfig, height: int, width: int) -> nn.Sequential:
    """Convolutions (ReLU after each) -> flatten (and keypoints, `cnn_keypoints`) -> linear -> ReLU:
    [B, 1, H, W] -> [B, embedding]."""
    layers, c_in, h, w = [], 1, height, width
    for c, k, s in zip(cfg.cnn_channels, cfg.cnn_kernels, cfg.cnn_strides):
        conv = nn.Conv2d(c_in, c, k, stride=s)
        nn.init.orthogonal_(conv.weight, math.sqrt(2))
        nn.init.zeros_(conv.bias)
        layers += [conv, nn.ReLU()]
        c_in, h, w = c, (h - k) // s + 1, (w - k) // s + 1
        if h < 1 or w < 1:
            raise ValueError(f"network.cnn_*: a {height}x{width} image is smaller than the convolutions need")
    features = c_in * h * w + (3 * c_in if cfg.cnn_keypoints else 0)
    lin = nn.Linear(features, cfg.embedding)
    nn.init.orthogonal_(lin.weight, math.sqrt(2))
    nn.init.zeros_(lin.bias)
    return nn.Sequential(*layers, Keypoints(h, w) if cfg.cnn_keypoints else nn.Flatten(), lin, nn.ReLU())


class VisionActor(nn.Module):
    """Gaussian policy on (image, state[:, :state_dim]) with a state-independent log std."""

    def __init__(self, state_dim: int, act_dim: int, cfg: NetworkConfig, image_shape: tuple[int, int],
                 init_action: torch.Tensor | None = None):
        super().__init__()
        self.state_dim = state_dim
        self.image_shape = tuple(image_shape)
        self.encoder = encoder(cfg, *self.image_shape)
        self.head = mlp(cfg.embedding + state_dim, cfg.actor_hidden, act_dim, cfg.activation, 0.01)
        self.bf16 = cfg.bf16
        if init_action is not None:
            # hover thrust, as the MLP actor: without it the drone climbs out at every start
            with torch.no_grad():
                self.head[-1].bias.copy_(init_action)
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(cfg.init_std)))
        self.min_log_std = math.log(cfg.min_std) if cfg.min_std > 0 else -20.0

    def embed(self, image: torch.Tensor) -> torch.Tensor:
        """uint8 [B, H, W] -> [B, embedding]."""
        if image.dim() != 3 or tuple(image.shape[1:]) != self.image_shape:
            raise ValueError(f"image: expected [batch, {self.image_shape[0]}, {self.image_shape[1]}], "
                             f"got {list(image.shape)}")
        return run_net(self.encoder, image.unsqueeze(1).to(torch.float32) / 255.0, self.bf16)

    def mean_from(self, embedding: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """The mean action of an image's embedding beside the normalized observation's state values."""
        return run_net(self.head, torch.cat([embedding, obs[:, :self.state_dim]], -1), self.bf16)

    def forward(self, obs: torch.Tensor, image: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """obs: the normalized observation [B, D >= state_dim]; image: uint8 [B, H, W]."""
        mean = self.mean_from(self.embed(image), obs)
        return mean, self.log_std.clamp(min=self.min_log_std).expand(obs.shape[0], -1)

    def distribution(self, obs: torch.Tensor, image: torch.Tensor) -> torch.distributions.Normal:
        mean, log_std = self(obs, image)
        return torch.distributions.Normal(mean, log_std.exp())
