"""The actor and critic of IRRL (and the reference agents): plain MLPs in torch.

Both take the state scaled to [-1, 1] by the task's observation bounds (constant entries,
such as z0 = 0, map to 0). Architecture (defaults; Table 1 of the paper asks for about 200k
parameters each): actor ``obs -> 512 -> 384 -> 6`` with ReLU and a tanh output, 202,374
parameters on Pass-v0 (203,398 on Chip-v0); critic ``(obs, action) -> 512 -> 384 -> 1`` with
ReLU, 203,521 (204,545).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


def mlp(sizes: list[int], out_act: nn.Module | None = None) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU())
    if out_act is not None:
        layers.append(out_act)
    return nn.Sequential(*layers)


class ObsScaler(nn.Module):
    """Affine map of physical observations onto [-1, 1] (a constant entry maps to 0)."""

    def __init__(self, low: np.ndarray, high: np.ndarray) -> None:
        super().__init__()
        low, high = np.asarray(low, dtype=np.float32), np.asarray(high, dtype=np.float32)
        span = np.where(high > low, high - low, 1.0)
        self.register_buffer("centre", torch.as_tensor((high + low) / 2))
        self.register_buffer("half_span", torch.as_tensor(span / 2))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return (obs - self.centre) / self.half_span


class Actor(nn.Module):
    """Deterministic policy mu(s) in [-1, 1]^6."""

    def __init__(self, low: np.ndarray, high: np.ndarray, hidden: tuple[int, ...] = (512, 384), action_dim: int = 6):
        super().__init__()
        self.scale = ObsScaler(low, high)
        self.net = mlp([len(low), *hidden, action_dim], nn.Tanh())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(self.scale(obs))


class Critic(nn.Module):
    """Q(s, a): in a one-step problem, the expected reward of kick a from state s."""

    def __init__(self, low: np.ndarray, high: np.ndarray, hidden: tuple[int, ...] = (512, 384), action_dim: int = 6):
        super().__init__()
        self.scale = ObsScaler(low, high)
        self.net = mlp([len(low) + action_dim, *hidden, 1])

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([self.scale(obs), action], dim=-1)).squeeze(-1)
