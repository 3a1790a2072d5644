"""Every task as a dm_control suite environment, in dm_control's style: ``load(task_name)`` and ``ALL_TASKS``.

::

    from football_bench import suite

    env = suite.load(suite.ALL_TASKS[0], task_kwargs={"random": 0})  # or any name get_task takes
    step = env.reset()
    step = env.step(np.zeros(6, np.float32))  # the kick: LAST, discount 0
    env.physics.ball_position(), env.physics.render(240, 320, camera_id="side")

Both derive from the task registry (``football_bench.tasks.TASKS``): a task registered at run time loads too.
The physics and the task are ``football_bench.envs.dm_control_env``'s.
"""

from __future__ import annotations

from typing import Any

from dm_control.rl import control

from football_bench.envs.dm_control_env import KickPhysics, KickTask
from football_bench.tasks import TASKS, get_task


def load(
    task_name: str, task_kwargs: dict[str, Any] | None = None, environment_kwargs: dict[str, Any] | None = None
) -> control.Environment:
    """The task ``task_name`` (a short name, an id or a gymnasium id) as a ``control.Environment``;
    ``task_kwargs`` go to ``KickTask`` (``random``: a seed), ``environment_kwargs`` to the environment
    (``flat_observation``, ``time_limit`` ...)."""
    task = get_task(task_name)
    return control.Environment(
        KickPhysics.from_task(task), KickTask(task, **(task_kwargs or {})), **(environment_kwargs or {})
    )


def __getattr__(name: str) -> tuple[str, ...]:
    """``ALL_TASKS``: the ids of the registered tasks, those registered so far."""
    if name == "ALL_TASKS":
        return tuple(task.id for task in TASKS.values())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
