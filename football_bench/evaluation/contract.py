"""The submission contract: what an agent is, how a file provides one, and the checks on it.

An agent file defines ``Agent``. The harness constructs it as ``Agent(spec)`` with a
:class:`TaskSpec`, may call ``reset(seed)``, then calls ``act(obs)`` on batches of
observations ``(n, obs_dim)`` float32 and expects actions ``(n, 6)`` of a floating dtype in
[-1, 1], the same for the same observations. The agent never builds the environment.
See ``docs/submitting.md``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from football_bench.version import BENCHMARK_VERSION

if TYPE_CHECKING:  # the agent process imports this module: it stays clear of the simulator
    from football_bench.tasks import Task


CATEGORIES = ("learning", "model-based", "heuristic", "baseline", "unspecified")
"""What an agent's optional ``category`` attribute may say (the result schema's list)."""


class AgentError(Exception):
    """An agent broke the contract; the message says what and what to do."""


@dataclass(frozen=True)
class TaskSpec:
    """What an agent is told about its task."""

    task_id: str
    """Versioned task id, ``<Name>-v<version>``."""
    obs_names: tuple[str, ...]
    obs_low: np.ndarray
    obs_high: np.ndarray
    action_dim: int
    benchmark_version: int

    @property
    def observation_space(self):
        """The observation space as a gymnasium ``Box`` (needs gymnasium)."""
        from gymnasium import spaces

        return spaces.Box(self.obs_low.astype(np.float32), self.obs_high.astype(np.float32), dtype=np.float32)

    @property
    def action_space(self):
        """The action space as a gymnasium ``Box`` (needs gymnasium)."""
        from gymnasium import spaces

        return spaces.Box(-1.0, 1.0, (self.action_dim,), dtype=np.float32)

    @property
    def task_name(self) -> str:
        """The task's short name: its id's first part in lower case (``register_task`` holds every task to it)."""
        return self.task_id.split("-")[0].lower()

    def to_json(self) -> dict:
        """The spec as JSON, as the agent process receives it."""
        return {
            "task_id": self.task_id,
            "obs_names": list(self.obs_names),
            "obs_low": self.obs_low.tolist(),
            "obs_high": self.obs_high.tolist(),
            "action_dim": self.action_dim,
            "benchmark_version": self.benchmark_version,
        }

    @classmethod
    def from_json(cls, d: dict) -> TaskSpec:
        low, high = np.asarray(d["obs_low"], dtype=np.float64), np.asarray(d["obs_high"], dtype=np.float64)
        return cls(
            str(d["task_id"]),
            tuple(map(str, d["obs_names"])),
            low,
            high,
            int(d["action_dim"]),
            int(d["benchmark_version"]),
        )


def task_spec(task: Task) -> TaskSpec:
    from football_bench.tasks import ACTION_DIM

    return TaskSpec(task.id, task.obs_names, task.obs_low.copy(), task.obs_high.copy(), ACTION_DIM, BENCHMARK_VERSION)


@runtime_checkable
class Agent(Protocol):
    """A benchmark agent. ``reset(seed)`` is optional."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions ``(n, 6)`` in [-1, 1] for observations ``(n, obs_dim)``; deterministic."""
        ...


@dataclass(frozen=True)
class LoadedAgent:
    agent: Agent
    name: str
    path: Path
    sha256: str


def load_agent(path: str | Path, spec: TaskSpec) -> LoadedAgent:
    """Import the agent file at ``path`` and construct its ``Agent(spec)``. (A training run's ``policy.pt``
    is not an agent file: ``football_bench.algorithms.run_agent`` makes one for it.)"""
    path = Path(path)
    if not path.is_file():
        raise AgentError(f"{path}: no such agent file. Give the path of a Python file that defines `class Agent`.")
    source = path.read_bytes()
    module_name = f"football_bench_agent_{hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:12]}"
    try:
        compile(source, str(path), "exec")
    except SyntaxError as exc:
        raise AgentError(
            f"{path}:{exc.lineno}: syntax error: {exc.msg}. Fix the file so that Python can import it."
        ) from None
    module_spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(module_spec)
    sys.modules[module_name] = module
    folder = str(path.resolve().parent)
    sys.path.insert(0, folder)  # so that an agent file can import its siblings
    try:
        module_spec.loader.exec_module(module)
    except Exception as exc:
        raise AgentError(
            f"{path}: importing the file raised {describe_exception(exc)}. Fix the import so the file loads."
        ) from exc
    finally:
        sys.path.remove(folder)
    cls = getattr(module, "Agent", None)
    if cls is None or not callable(cls):
        raise AgentError(
            f"{path}: defines no `Agent`. Add `class Agent:` with `__init__(self, spec)` and "
            "`act(self, obs) -> actions (n, 6)`; see docs/submitting.md."
        )
    try:
        agent = cls(spec)
    except Exception as exc:
        raise AgentError(
            f"{path}: `Agent(spec)` raised {describe_exception(exc)}. The constructor must succeed for {spec.task_id}."
        ) from exc
    if not callable(getattr(agent, "act", None)):
        raise AgentError(f"{path}: `Agent` has no `act(obs)` method. Add one that returns actions (n, 6).")
    name = str(getattr(agent, "name", path.stem))
    return LoadedAgent(agent, name, path, hashlib.sha256(source).hexdigest())


def describe_exception(exc: BaseException) -> str:
    frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
    at = f" at {Path(frame.filename).name}:{frame.lineno}" if frame else ""
    return f"{type(exc).__name__}: {exc}{at}"


def invoke_act(
    agent: Agent, obs: np.ndarray, where: str, catch: tuple[type[BaseException], ...] = (Exception,)
) -> object:
    """``agent.act(obs)`` on float32 observations; an exception of the agent's (of the kinds in
    ``catch``) raises :class:`AgentError`. The agent process catches every kind: there, even a
    ``KeyboardInterrupt`` or ``SystemExit`` is the agent's own doing."""
    try:
        return agent.act(obs.astype(np.float32))
    except AgentError:
        raise
    except catch as exc:
        raise AgentError(
            f"{where}: `act` raised {describe_exception(exc)} on a batch of {obs.shape[0]} observations."
        ) from exc


def call_act(agent: Agent, obs: np.ndarray, where: str) -> np.ndarray:
    """``agent.act(obs)`` checked against the contract; a broken answer raises :class:`AgentError`."""
    from football_bench.tasks import ACTION_DIM

    return check_actions(invoke_act(agent, obs, where), obs.shape[0], ACTION_DIM, where)


def check_actions(actions: object, n: int, action_dim: int, where: str) -> np.ndarray:
    """Actions as float64 when they follow the contract (shape ``(n, action_dim)``, a floating dtype,
    finite, in [-1, 1]); otherwise :class:`AgentError` saying what to fix."""
    if not isinstance(actions, np.ndarray):
        raise AgentError(
            f"{where}: `act` returned {type(actions).__name__}; return a numpy array of shape ({n}, {action_dim})."
        )
    if actions.shape != (n, action_dim):
        raise AgentError(
            f"{where}: `act` returned shape {actions.shape} for {n} observations; expected ({n}, {action_dim})."
        )
    if not np.issubdtype(actions.dtype, np.floating):
        raise AgentError(f"{where}: `act` returned dtype {actions.dtype}; return float32 or float64 actions.")
    bad = ~np.isfinite(actions)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise AgentError(f"{where}: `act` returned {actions[row, col]} at [{row}, {col}]; every action must be finite.")
    out = np.abs(actions) > 1.0
    if out.any():
        row, col = np.argwhere(out)[0]
        raise AgentError(
            f"{where}: `act` returned {actions[row, col]:.6g} at [{row}, {col}], outside [-1, 1]; "
            "clip or squash (e.g. tanh) the actions."
        )
    return actions.astype(np.float64)


def check_deterministic(agent: Agent, obs: np.ndarray, first: np.ndarray, where: str) -> None:
    """``act`` must give the same actions for the same observations."""
    again = call_act(agent, obs, where)
    if not np.array_equal(first, again):
        row = int(np.argmax(np.any(first != again, axis=1)))
        raise AgentError(
            f"{where}: `act` is not deterministic: two calls on the same observations differ (first at row {row}). "
            "Seed any randomness in `reset(seed)` or derive it from the observation."
        )
