"""Thin adapters from the tasks to RL interfaces: gymnasium (single and vector), dm_env, dm_control
(``football_bench.suite``) and Stable-Baselines3's ``VecEnv``.

``KickDmEnv`` and ``KickSb3VecEnv`` load on first use, so that importing the package (which
registers the gymnasium ids) needs neither dm_env nor Stable-Baselines3.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

import gymnasium as gym

from football_bench.envs.gym_env import KickEnv, KickVectorEnv, class_name
from football_bench.tasks import Task, on_register

if TYPE_CHECKING:
    from football_bench.envs.dm_env_env import KickDmEnv
    from football_bench.envs.sb3_vec_env import KickSb3VecEnv

_LAZY = {"KickDmEnv": "football_bench.envs.dm_env_env", "KickSb3VecEnv": "football_bench.envs.sb3_vec_env"}

__all__ = ["KickDmEnv", "KickEnv", "KickSb3VecEnv", "KickVectorEnv", "env_id", "register_envs"]


def __getattr__(name: str) -> type:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
