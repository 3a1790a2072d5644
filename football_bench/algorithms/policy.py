"""Reference agents backed by a trained network: the weights file is next to the agent file.

A ``policy.pt`` of ``football-bench train`` holds the acting network only: IRRL's actor, or
(with an ``algorithm`` key) the acting part of a Stable-Baselines3 policy.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from football_bench.algorithms.networks import Actor
from football_bench.algorithms.run_agent import policy_name
from football_bench.tasks import get_task


class ActorAgent:
    """An agent that acts with a saved policy (``policy.pt`` of a training run), deterministically.

    Subclasses set ``weights`` (a path) and ``name``.
    """

    weights: ClassVar[Path]
    name: ClassVar[str] = "actor"
    category: ClassVar[str] = "learning"

    def __init__(self, spec) -> None:
        try:
            saved = torch.load(self.weights, weights_only=True)
        except Exception as exc:  # not a torch file, or one whose unpickling would run code
            reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise ValueError(
                f"{self.weights.name} is not a policy file of `football-bench train` ({reason})."
            ) from None
        if saved["task"] != spec.task_name:
            raise ValueError(f"{self.weights.name} was trained on {saved['task']!r}, not {spec.task_name!r}.")
        self.training_samples = int(saved["samples"])
        if "algorithm" in saved:
            from football_bench.algorithms.baselines import load_acting_policy

            policy = load_acting_policy(saved, spec.observation_space, spec.action_space)
            self._act = lambda obs: policy.predict(obs.astype(np.float32), deterministic=True)[0]
        else:
            actor = Actor(spec.obs_low, spec.obs_high, tuple(saved["hidden"]), saved.get("head", "cube"))
            actor.load_state_dict(saved["state_dict"])
            actor.eval()

            def act(obs: np.ndarray) -> np.ndarray:
                return actor(torch.as_tensor(obs, dtype=torch.float32)).numpy()

            # An actor trained on the task's folded states (IRRLConfig.mirror) acts through the fold.
            self._act = partial(get_task(spec.task_id).act_folded, act) if saved.get("mirror") else act

    @torch.no_grad()
    def act(self, obs: np.ndarray) -> np.ndarray:
        return self._act(obs)


def weights_agent(weights: str | Path, name: str) -> type[ActorAgent]:
    """An ``Agent`` class acting with the ``policy.pt``-style file ``weights``."""
    return type("Agent", (ActorAgent,), {"weights": Path(weights), "name": name})


def policy_agent(weights: Path, spec) -> ActorAgent:
    """An agent for a run's ``policy.pt`` in this process, named after the run (``diagnose``; an evaluation
    runs the agent file of ``run_agent.agent_file`` in its own process)."""
    return weights_agent(weights, policy_name(weights))(spec)
