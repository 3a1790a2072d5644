"""Stable-Baselines3's ``VecEnv`` over the native vector env: one engine call per step for all sub-envs.

SB3 does not take gymnasium's ``VectorEnv``; this adapter forwards ``KickVectorEnv`` as it is
(same-step autoreset, as SB3 expects: the flown states go to ``info["terminal_observation"]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from football_bench.envs.gym_env import KickVectorEnv
from football_bench.physics import Engine
from football_bench.tasks import Task


class KickSb3VecEnv(VecEnv):
    """``num_envs`` kicks of a task per step, for SB3's learners. ``seed(s)`` seeds the whole batch."""

    def __init__(self, task: Task | str, num_envs: int, engine: Engine | str = "fast") -> None:
        self.vec = KickVectorEnv(task, num_envs, engine)
        super().__init__(num_envs, self.vec.single_observation_space, self.vec.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        obs, _ = self.vec.reset(seed=self._seeds[0])
        self._reset_seeds()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        obs, reward, terminated, _, info = self.vec.step(self._actions)
        self._actions = None
        infos = [
            {"terminal_observation": final, "is_success": bool(ok), "TimeLimit.truncated": False}
            for final, ok in zip(info["final_obs"], info["final_info"]["is_success"], strict=True)
        ]
        return obs, reward.astype(np.float32), terminated, infos

    def close(self) -> None:
        self.vec.close()

    def _count(self, indices: VecEnvIndices) -> int:
        return len(list(self._get_indices(indices)))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.vec, attr_name)] * self._count(indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.vec, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: VecEnvIndices = None, **kwargs: Any) -> list[Any]:
        return [getattr(self.vec, method_name)(*args, **kwargs)] * self._count(indices)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False] * self._count(indices)
