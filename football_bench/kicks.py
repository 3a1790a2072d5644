"""The agents of the tasks' hand-made kick laws (``Task.kick_laws``): ``heuristic`` (vacuum ballistics,
no spin; every built-in task has one) and ``curl`` (curled lobs, where a task has them).

They anchor the scale (``agents/heuristic.py`` and ``agents/curl.py`` are these agents), and a training
config may start its actor from one by name (``start_agent = "curl"``): library code, so that a config
works wherever the package is installed. The laws themselves live in their task's module.
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path
from typing import ClassVar

import numpy as np

from football_bench.evaluation.contract import LoadedAgent, TaskSpec, load_agent
from football_bench.tasks import KickLaw, Task, get_task


def kick_law(task: Task, law: str) -> KickLaw:
    """The kick law ``law`` of ``task``, or a ``ValueError`` naming the laws it has."""
    laws = task.kick_laws()
    if law not in laws:
        raise ValueError(
            f"{task.id} has no {law!r} kick law; its kick laws: {', '.join(laws) or 'none'}. "
            "Use one of those, or an agent file."
        )
    return laws[law]


class KickLawAgent:
    """An agent that kicks by its task's kick law ``law`` (the class's, or the one given)."""

    law: ClassVar[str] = ""
    category = "heuristic"

    def __init__(self, spec: TaskSpec, law: str | None = None) -> None:
        self.name = law or self.law
        self.kicks = kick_law(get_task(spec.task_id), self.name)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.kicks(np.asarray(obs, dtype=np.float64)).astype(np.float32)


class HeuristicAgent(KickLawAgent):
    """Aims with vacuum ballistics and no spin: its misses show how much drag and Magnus lift matter."""

    law = "heuristic"


class CurlAgent(KickLawAgent):
    """Curled kicks fixed by hand: how far a hand-made curl gets, and where an IRRL actor may start."""

    law = "curl"


KICK_LAWS: dict[str, type[KickLawAgent]] = {agent.law: agent for agent in (HeuristicAgent, CurlAgent)}
"""The agents of the kick laws by name, for agent files and a config's ``start_agent``."""


def load_start_agent(start: str, spec: TaskSpec) -> LoadedAgent:
    """A config's ``start_agent``: a kick law of the task by name (its sha256 that of the task module's
    source, where the law is), else the path of an agent file, relative to the working directory."""
    task = get_task(spec.task_id)
    if start not in task.kick_laws():
        if not Path(start).is_file():
            raise ValueError(
                f"start_agent {start!r}: neither a kick law of {task.id} ({', '.join(task.kick_laws()) or 'none'}) "
                'nor an agent file; give one of those, or start_agent = "" for the random initialization.'
            )
        return load_agent(start, spec)
    agent = KickLawAgent(spec, start)
    source = Path(inspect.getfile(type(task)))
    return LoadedAgent(agent, agent.name, source, hashlib.sha256(source.read_bytes()).hexdigest())
