"""dm_env adapter: a task as a ``dm_env.Environment`` of one-step episodes (discount 0 at the end)."""

from __future__ import annotations

import dm_env
import numpy as np
from dm_env import specs

from football_bench.envs.info import outcome_info, single
from football_bench.physics import Engine
from football_bench.tasks import ACTION_DIM, Task, get_task


def kick_spec() -> specs.BoundedArray:
    """The action of every task: a normalized kick (``football_bench.tasks.action_to_kick``)."""
    return specs.BoundedArray((ACTION_DIM,), np.float32, -1.0, 1.0, name="kick")


class KickDmEnv(dm_env.Environment):
    """``reset()`` draws a take-off state (FIRST); ``step(a)`` flies the kick and returns the LAST
    time step with the reward and discount 0. A ``step`` after LAST starts a new episode, as
    dm_env prescribes. ``last_info`` holds the last kick's reward terms, events and parameters."""

    def __init__(self, task: Task | str, seed: int | None = None, engine: Engine | str = "fast") -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        self.engine = self.task.engine(engine)
        self._rng = np.random.default_rng(seed)
        self._state: np.ndarray | None = None
        self.last_info: dict[str, object] | None = None

    def reset(self) -> dm_env.TimeStep:
        self._state = self.task.sample_states(self._rng, 1)[0]
        return dm_env.restart(self._state.astype(np.float32))

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        if self._state is None:
            return self.reset()
        state, self._state = self._state, None
        outcome, _ = self.task.fly(state[None], np.asarray(action)[None], self._rng, engine=self.engine)
        outcome = outcome.reshape(1)
        self.last_info = single(outcome_info(outcome))
        return dm_env.termination(float(outcome.reward[0]), state.astype(np.float32))

    def observation_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray(
            (self.task.obs_dim,),
            np.float32,
            self.task.obs_low.astype(np.float32),
            self.task.obs_high.astype(np.float32),
            name="state",
        )

    def action_spec(self) -> specs.BoundedArray:
        return kick_spec()

    def reward_spec(self) -> specs.Array:
        return specs.Array((), np.float64, name="reward")
