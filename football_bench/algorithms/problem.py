"""What a one-step learner trains on: states to draw and (state, action) pairs to score K times.

``TaskProblem`` wraps a benchmark task (the batched task API); tests use small problems
with a known optimum through the same interface.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from football_bench.tasks import Task, get_task


class OneStepProblem(Protocol):
    obs_low: np.ndarray
    obs_high: np.ndarray

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray: ...

    def score(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator, repeats: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rewards and success flags, each ``(n, repeats)``, of fresh uncertain outcomes."""
        ...


class TaskProblem:
    """A benchmark task as a one-step problem, flown on the given engine."""

    def __init__(self, task: Task | str, engine: str = "fast") -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        self.engine = self.task.engine(engine)
        self.obs_low, self.obs_high = self.task.obs_low, self.task.obs_high

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.task.sample_states(rng, n)

    def score(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator, repeats: int
    ) -> tuple[np.ndarray, np.ndarray]:
        outcome, _ = self.task.fly(states, actions, rng, repeats=repeats, engine=self.engine)
        return outcome.reward, outcome.success

    def fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The task's mirror fold (``Task.fold``): the states with one side mirrored, and which were."""
        return self.task.fold(states)
