"""What a one-step learner trains on: states to draw and (state, action) pairs to score K times.

``TaskProblem`` wraps a benchmark task (the batched task API) on the host; ``DeviceTaskProblem``
the same task on a torch device, in tensors there. Tests use small problems with a known optimum
through the same interface.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

import numpy as np
import torch

from football_bench.physics import make_engine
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


@contextmanager
def torch_threads_held() -> Iterator[None]:
    """Keep torch's thread count across a fast-engine call: each parallel numba launch sets the OpenMP
    runtime's thread count, which torch shares, to numba's (all cores by default), which would undo a
    run's one-thread setting (``OMP_NUM_THREADS=1``, ``torch.set_num_threads``) after its first flight."""
    threads = torch.get_num_threads()
    try:
        yield
    finally:
        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)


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
        with torch_threads_held():
            outcome, _ = self.task.fly(states, actions, rng, repeats=repeats, engine=self.engine)
        return outcome.reward, outcome.success

    def fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The task's mirror fold (``Task.fold``): the states with one side mirrored, and which were."""
        return self.task.fold(states)


def resolve_device(device: str) -> torch.device | None:
    """The torch device that ``--device`` names, or None for the host path (``cpu``); ``auto``: CUDA where
    torch sees a GPU, else the host. Refuses a CUDA device torch cannot use, saying what to do."""
    if device == "auto":
        return torch.device("cuda") if torch.cuda.is_available() else None
    if device == "cpu":
        return None
    try:
        resolved = torch.device(device)
    except RuntimeError:
        raise ValueError(f"device {device!r}: choose cpu, cuda, cuda:N or auto.") from None
    if resolved.type != "cuda":
        raise ValueError(f"device {device!r}: choose cpu, cuda, cuda:N or auto.")
    if not torch.cuda.is_available():
        raise ValueError(
            f"device {device!r} asked for, but this torch ({torch.__version__}) sees no CUDA GPU "
            "(torch.cuda.is_available() is False): install a CUDA build of torch on a machine with a GPU, "
            "or train with --device cpu (or auto)."
        )
    if resolved.index is not None and resolved.index >= torch.cuda.device_count():
        raise ValueError(f"device {device!r}: this machine has {torch.cuda.device_count()} CUDA device(s).")
    return resolved


class DeviceTaskProblem:
    """A benchmark task on a torch device: states and flights' parameters drawn there from torch generators,
    flown by the torch engine (float64) and scored on tensors, nothing leaving the device."""

    def __init__(self, task: Task | str, device: torch.device | str = "cpu") -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        self.device = torch.device(device)
        self.engine = make_engine("torch", device=self.device)
        self.obs_low, self.obs_high = self.task.obs_low, self.task.obs_high

    def sample_states(self, rng: torch.Generator, n: int) -> torch.Tensor:
        return self.task.sample_states_on(rng, n)

    def score(
        self, states: torch.Tensor, actions: torch.Tensor, rng: torch.Generator, repeats: int
    ) -> tuple[torch.Tensor, torch.Tensor]:
        outcome = self.task.fly_tensors(states, actions, rng, self.engine, repeats)  # type: ignore[arg-type]
        return outcome.reward, outcome.success

    def fold(self, states: torch.Tensor | np.ndarray) -> tuple[torch.Tensor | np.ndarray, torch.Tensor | np.ndarray]:
        """The task's mirror fold (``Task.fold``), on tensors where the states are tensors."""
        return self.task.fold(states)
