"""The benchmark's tasks: states, events, rewards and success. No RL library in sight."""

from __future__ import annotations

from football_bench.tasks.action import ACTION_DIM, action_to_kick, kick_to_action, mirror_actions
from football_bench.tasks.base import Outcome, Task, TaskEvent, time_reward
from football_bench.tasks.chip_v0 import ChipTask
from football_bench.tasks.pass_v0 import PassTask
from football_bench.tasks.shot_v0 import ShotTask

TASKS: dict[str, Task] = {"pass": PassTask(), "chip": ChipTask(), "shot": ShotTask()}
"""Tasks by short name; ``get_task`` also accepts versioned ids such as ``"Pass-v0"``."""


def get_task(name: str) -> Task:
    """A task by short name (``"pass"``, ``"chip"``) or versioned id (``"Pass-v0"``, ``"Chip-v0"``)."""
    for task in TASKS.values():
        if name in (task.name, task.id, f"football_bench/{task.id}"):
            return task
    known = ", ".join(f"{t.name} ({t.id})" for t in TASKS.values())
    raise ValueError(f"unknown task {name!r}; known tasks: {known}.")


__all__ = [
    "ACTION_DIM",
    "TASKS",
    "ChipTask",
    "Outcome",
    "PassTask",
    "ShotTask",
    "Task",
    "TaskEvent",
    "action_to_kick",
    "get_task",
    "kick_to_action",
    "mirror_actions",
    "time_reward",
]
