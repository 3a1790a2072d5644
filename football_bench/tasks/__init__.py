"""The benchmark's tasks: states, events, rewards and success, and all the rest each task is. No RL library in sight.

``TASKS`` is the one registry: the gymnasium ids, the command line's choices, the leaderboard,
the reproduction, plots and renders all derive from it. A task is one module (a :class:`Task`
subclass) and one scene; :func:`register_task` adds one at run time.
"""

from __future__ import annotations

import re
from collections.abc import Callable

from football_bench.tasks.action import ACTION_DIM, action_to_kick, kick_to_action, mirror_actions
from football_bench.tasks.base import EndView, KickLaw, Outcome, Outline, Pose, Task, TaskEvent, time_reward
from football_bench.tasks.chip_v0 import ChipTask
from football_bench.tasks.pass_v0 import PassTask
from football_bench.tasks.shot_v0 import ShotTask

TASKS: dict[str, Task] = {}
"""Tasks by short name, in the order they were registered; ``get_task`` also accepts versioned ids."""
_LISTENERS: list[Callable[[Task], None]] = []
_NAME = re.compile(r"[a-z][a-z0-9]*")


def known_tasks() -> str:
    """The registered tasks, for messages: ``pass (Pass-v0), chip (Chip-v0), ...``."""
    return ", ".join(f"{t.name} ({t.id})" for t in TASKS.values())


def get_task(name: str) -> Task:
    """A task by short name (``pass``), versioned id (``Pass-v0``) or gymnasium id (``football_bench/Pass-v0``)."""
    for task in TASKS.values():
        if name in (task.name, task.id, f"football_bench/{task.id}"):
            return task
    raise ValueError(f"unknown task {name!r}; known tasks: {known_tasks()}.")


def task_name(text: str) -> str:
    """The short name of the task ``text`` names in any form :func:`get_task` takes (``Pass-v0`` gives
    ``pass``); ``text`` itself where it names none, so that the caller's own check refuses it."""
    try:
        return get_task(text).name
    except ValueError:
        return text


def register_task(task: Task) -> Task:
    """Add ``task`` to ``TASKS`` (and so to every registry derived from it: its gymnasium id
    ``football_bench/<id>`` where gymnasium is installed); returns it. Its name must be lower-case
    letters and digits, its id ``<Name>-v<version>``, and its name, id and seed key new."""
    if not isinstance(task, Task):
        raise TypeError(f"register_task takes a Task instance, not {type(task).__name__}.")
    if not _NAME.fullmatch(task.name) or task.id != f"{task.name.capitalize()}-v{task.version}":
        raise ValueError(
            f"task {task.id!r} named {task.name!r}: a name is lower-case letters and digits and the id "
            f"<Name>-v<version>, e.g. {task.name.capitalize()}-v{task.version}."
        )
    for other in TASKS.values():
        if task.name == other.name or task.id == other.id or task.seed_key == other.seed_key:
            raise ValueError(
                f"task {task.id} clashes with the registered {other.id} (name, id or seed key {task.seed_key}); "
                f"every task needs its own. Known tasks: {known_tasks()}."
            )
    if len(task.reliability_labels) != len(task.reliability_states()):
        raise ValueError(
            f"task {task.id} has {len(task.reliability_labels)} reliability labels for "
            f"{len(task.reliability_states())} reliability states; give one label per state."
        )
    TASKS[task.name] = task
    for listener in _LISTENERS:
        listener(task)
    return task


def on_register(listener: Callable[[Task], None]) -> None:
    """Call ``listener(task)`` for every registered task, now and whenever one is registered (how the
    gymnasium adapters register ids without the tasks knowing of them). Idempotent."""
    if listener in _LISTENERS:
        return
    _LISTENERS.append(listener)
    for task in list(TASKS.values()):
        listener(task)


for _task in (PassTask(), ChipTask(), ShotTask()):
    register_task(_task)

__all__ = [
    "ACTION_DIM",
    "TASKS",
    "ChipTask",
    "EndView",
    "KickLaw",
    "Outcome",
    "Outline",
    "PassTask",
    "Pose",
    "ShotTask",
    "Task",
    "TaskEvent",
    "action_to_kick",
    "get_task",
    "kick_to_action",
    "known_tasks",
    "mirror_actions",
    "on_register",
    "register_task",
    "task_name",
    "time_reward",
]
