"""The actor and critic of IRRL (and the reference agents): plain MLPs in torch.

Both take the state scaled to [-1, 1] by the task's observation bounds (constant entries,
such as z0 = 0, map to 0). Architecture (defaults; Table 1 of the paper asks for about 200k
parameters each): actor ``obs -> 512 -> 384 -> 6`` with ReLU and an output head, 199,814 +
512 per observation entry (202,374 for 5 entries); critic ``(obs, action) -> 512 -> 384 -> 1``
with ReLU, 200,961 + 512 per entry (203,521).

The actor's head (no parameters of its own) is one of ``ACTOR_HEADS``:

- ``cube``: tanh on each entry, the whole action box. Where the velocity triple or the spin
  triple lies outside its unit ball the task scales the kick down to the cap (SPEC §3), so a
  whole region of actions gives the same kick, Q is flat there and grad_a Q cannot pull the
  actor out once it is there.
- ``ball``: maps onto the actions the task does not rescale, one action per kick: the spin
  triple radially squashed into the open unit ball, the velocity triple
  ``(a0, a1, (a2 + 1) / 2)`` into the open upper half ball. Every kick below the caps stays
  reachable and the gradient never vanishes on a plateau of the cap. A zero output is a 4 m/s
  hop straight up (``RISE_OFFSET``), not the cube's 17 m/s kick, which reaches the 12 m ceiling:
  a kick that ends its flight fast is paid eq. 41's time term in full, and an actor whose first
  steps follow that gradient ends on a plateau of full-speed lobs into the ceiling.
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


def _squash(raw: torch.Tensor) -> torch.Tensor:
    """Radial squash of R^k into the open unit ball: direction kept, length ``tanh(|raw|)``."""
    norm = torch.sqrt((raw * raw).sum(-1, keepdim=True) + 1e-12)
    return raw * (torch.tanh(norm) / norm)


RISE_OFFSET = -2.0
"""Added to the ball head's vertical output: sigmoid(-2) = 0.12 of the 34 m/s cap at zero output."""


def ball_head(raw: torch.Tensor) -> torch.Tensor:
    """Unbounded ``(..., 6)`` onto the actions whose kicks are below both caps (module docstring)."""
    horizontal = _squash(raw[..., 0:2])
    room = torch.sqrt((1.0 - (horizontal * horizontal).sum(-1, keepdim=True)).clamp_min(1e-12))
    rise = room * torch.sigmoid(raw[..., 2:3] + RISE_OFFSET)
    return torch.cat([horizontal, 2.0 * rise - 1.0, _squash(raw[..., 3:6])], dim=-1)


ACTOR_HEADS = {"cube": torch.tanh, "ball": ball_head}


class Actor(nn.Module):
    """Deterministic policy mu(s) in [-1, 1]^6, through one of ``ACTOR_HEADS``."""

    def __init__(self, low: np.ndarray, high: np.ndarray, hidden: tuple[int, ...] = (512, 384), head: str = "cube"):
        super().__init__()
        if head not in ACTOR_HEADS:
            raise ValueError(f"unknown actor head {head!r}; choose one of {sorted(ACTOR_HEADS)}.")
        self.scale = ObsScaler(low, high)
        self.net = mlp([len(low), *hidden, 6])
        self.head = ACTOR_HEADS[head]

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.net(self.scale(obs)))


class Critic(nn.Module):
    """Q(s, a): in a one-step problem, the expected reward of kick a from state s."""

    def __init__(self, low: np.ndarray, high: np.ndarray, hidden: tuple[int, ...] = (512, 384), action_dim: int = 6):
        super().__init__()
        self.scale = ObsScaler(low, high)
        self.net = mlp([len(low) + action_dim, *hidden, 1])

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([self.scale(obs), action], dim=-1)).squeeze(-1)
