"""Thin adapters from the tasks to RL interfaces: gymnasium (single and vector), dm_env and dm_control."""

from __future__ import annotations

import gymnasium as gym

from football_bench.envs.gym_env import class_name
from football_bench.tasks import Task, on_register


def env_id(task: Task) -> str:
    """A task's gymnasium id, ``football_bench/<Task.id>``."""
    return f"football_bench/{task.id}"


def _register(task: Task) -> None:
    if env_id(task) not in gym.registry:
        gym.register(
            id=env_id(task),
            entry_point=f"football_bench.envs.gym_env:{class_name(task)}",
            vector_entry_point=f"football_bench.envs.gym_env:{class_name(task, 'VectorEnv')}",
            disable_env_checker=False,
        )


def register_envs() -> None:
    """Register the gymnasium id of every task, those registered later too (idempotent)."""
    on_register(_register)
