"""Reference agents backed by a trained actor: the weights file is next to the agent file."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from football_bench.algorithms.networks import Actor


class ActorAgent:
    """An agent that acts with a saved actor (``policy.pt`` of a training run).

    Subclasses set ``weights`` (a path) and ``name``; ``act`` is the deterministic actor.
    """

    weights: ClassVar[Path]
    name: ClassVar[str] = "actor"
    category: ClassVar[str] = "learning"

    def __init__(self, spec) -> None:
        saved = torch.load(self.weights, weights_only=True)
        if saved["task"] != spec.task_name:
            raise ValueError(f"{self.weights.name} was trained on {saved['task']!r}, not {spec.task_name!r}.")
        self.actor = Actor(spec.obs_low, spec.obs_high, tuple(saved["hidden"]))
        self.actor.load_state_dict(saved["state_dict"])
        self.actor.eval()
        self.training_samples = int(saved["samples"])

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.actor(torch.as_tensor(obs, dtype=torch.float32)).numpy()


def policy_agent(weights: Path, spec, name: str) -> ActorAgent:
    """An agent for a run's ``policy.pt`` without writing an agent file (``evaluate runs/x/policy.pt``)."""
    cls = type("RunAgent", (ActorAgent,), {"weights": Path(weights), "name": name})
    return cls(spec)
