"""Gymnasium adapters: one-step episodes of a task, single and natively vectorized."""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from football_bench.envs.info import outcome_info, single
from football_bench.physics import Engine
from football_bench.tasks import ACTION_DIM, Task, get_task


def _spaces(task: Task) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(task.obs_low.astype(np.float32), task.obs_high.astype(np.float32), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)
    return obs, act


class KickEnv(gym.Env[np.ndarray, np.ndarray]):
    """A task as a gymnasium environment: ``reset()`` draws a take-off state, ``step(a)`` flies
    the kick once with fresh physical parameters and ends the episode. See ``PassEnv`` and
    ``ChipEnv`` for the two tasks' pages and ``docs/tasks.md`` for the equations.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "rgb_array_list"], "render_fps": 30}

    def __init__(self, task: Task | str, engine: Engine | str = "fast", render_mode: str | None = None) -> None:
        self.task = get_task(task) if isinstance(task, str) else task
        self.engine = self.task.engine(engine)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode={render_mode!r}; supported: {self.metadata['render_modes']} or None.")
        self.render_mode = render_mode
        self.observation_space, self.action_space = _spaces(self.task)
        self._state: np.ndarray | None = None
        self._shown: np.ndarray | None = None
        self.last_kick: dict[str, Any] | None = None
        """State, action, outcome and recorded flight of the last step (for renders)."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Draw a state; ``options={"state": s}`` sets one instead (checked against the task)."""
        super().reset(seed=seed)
        if options and "state" in options:
            self._state = self.task.check_states(options["state"])[0]
        else:
            self._state = self.task.sample_states(self.np_random, 1)[0]
        self._shown, self.last_kick = self._state, None
        return self._state.astype(np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._state is None:
            raise RuntimeError(f"{self.task.id}: call reset() before step(); each kick is a whole episode.")
        state, self._state = self._state, None
        outcome, flight = self.task.fly(
            state[None],
            np.asarray(action)[None],
            self.np_random,
            engine=self.engine,
            record=self.render_mode is not None,
        )
        outcome = outcome.reshape(1)
        self.last_kick = {"state": state, "action": np.asarray(action), "outcome": outcome, "flight": flight}
        return state.astype(np.float32), float(outcome.reward[0]), True, False, single(outcome_info(outcome))

    def render(self) -> np.ndarray | list[np.ndarray] | None:
        """``rgb_array``: the last frame of the last kick (before a kick: the take-off scene), the only
        frame rendered; ``rgb_array_list``: every frame of the last kick, in real time at ``render_fps``."""
        if self.render_mode is None:
            return None
        from football_bench.render import env_frames  # the renderer needs off-screen GL (EGL/OSMesa)

        if self._shown is None:
            raise RuntimeError(f"{self.task.id}: call reset() before render().")
        if self.render_mode == "rgb_array_list":
            return env_frames(self.task, self.last_kick, self._shown)
        return env_frames(self.task, self.last_kick, self._shown, last_only=True)[0]


class PassEnv(KickEnv):
    """``football_bench/Pass-v0``: pass to a player running at constant velocity (paper Scenario 1).

    ## Observation space
    ``Box(5,)`` float32, SI units: ``(x0, y0, z0, v_mx, v_my)``: the ball's take-off point [m]
    (5-30 m from the runner, z0 = 0) and the runner's velocity [m/s] (speed <= 10). The
    runner starts at the origin.

    ## Action space
    ``Box(-1, 1, (6,))``: ``v = 34 (a0, a1, (a2 + 1) / 2)`` m/s, ``w = 62.8 (a3, a4, a5)`` rad/s,
    each capped at its magnitude limit (``football_bench.tasks.action_to_kick``).

    ## Reward
    ``R1 = 14/9 (1 - delta^0.4) + 4/9 (1 - max(t_s - 0.055, 0)^0.15)`` (paper eq. 41), where
    ``delta`` is the ball's end distance from the runner's end position over its take-off
    distance from it and ``t_s = t_f / d_m``. ``info`` holds ``reward_accuracy`` and
    ``reward_time`` (summing to the reward), ``delta``, ``t_f``, ``t_s``, ``event``
    (``ground`` or ``ceiling``), ``end_pos``, ``is_success`` and the flight's parameters.

    ## Episode end
    After one step (``terminated=True``): the flight ends on the ground or at the 12 m ceiling.
    Success: landed with ``delta < 0.05``.

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: the paper's scenario as specified in SPEC.md version 0.
    """

    def __init__(self, engine: Engine | str = "fast", render_mode: str | None = None) -> None:
        super().__init__("pass", engine, render_mode)


class ChipEnv(KickEnv):
    """``football_bench/Chip-v0``: a free kick over or around a human wall into the goal (Scenario 2).

    ## Observation space
    ``Box(7,)`` float32: ``(x0, y0, z0, dr, x_w, y_w, z_w)``: take-off point [m]
    (x0 in [-20, 20], y0 in [-25, -15], z0 = 0), direction requirement dr (1: pass the wall on
    its -x side, 2: over it, 3: on its +x side) and the wall's centre [m] (z_w = 1.2, the
    wall's top at 2 z_w). The goal line is y = 0, the goal 7.32 m x 2.44 m centred on x = 0.

    ## Action space
    As ``PassEnv``.

    ## Reward
    First event wins: ground or ceiling, ``R21 = -2 delta`` (delta against the goal centre);
    crossing the wall plane in breach of dr, ``R22`` (eq. 46, four branches); crossing the goal
    plane, ``R23 = r23a / 2 + r23b / 2`` (eqs. 47-49). ``info`` holds ``reward_miss``,
    ``reward_wall``, ``reward_goal_accuracy`` and ``reward_goal_time`` (summing to the reward),
    ``delta``, ``t_f``, ``t_s`` (t_f / d_d), ``event`` (``ground``, ``ceiling``, ``wall``,
    ``goal_plane``), ``end_pos``, ``is_success`` and the flight's parameters.

    ## Episode end
    After one step. Success: the goal plane crossed with ``|x| < 3.66`` and ``0 < z < 2.44``,
    the wall rule met on the way.

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: the paper's scenario as specified in SPEC.md version 0.
    """

    def __init__(self, engine: Engine | str = "fast", render_mode: str | None = None) -> None:
        super().__init__("chip", engine, render_mode)


class ShotEnv(KickEnv):
    """``football_bench/Shot-v0``: a direct free kick past a goalkeeper who reacts after 0.25 s (SPEC §9).

    ## Observation space
    ``Box(4,)`` float32: ``(x0, y0, z0, x_k)``: take-off point [m] (x0 in [-15, 15], y0 in
    [-30, -18], z0 = 0) and the keeper's place on the goal line [m] (x_k in [-1, 1]). The goal
    line is y = 0, the goal 7.32 m x 2.44 m centred on x = 0.

    ## Action space
    As ``PassEnv``.

    ## Reward
    First event wins: ground or ceiling, ``-2 delta`` (delta against the goal centre); the goal
    plane outside the frame, eq. 47's outer branches (wide ``-0.068 |x| + 0.75``, over the bar
    ``-0.14 (z - 1.22) + 1.1708``); in the frame ``1.5 + 0.5 tanh(m / 0.5)``, where the keeper
    margin ``m = |(x - x_k, z - 1)| - (1 + 4 max(t_f - 0.25, 0))`` [m] (saved when ``m <= 0``).
    ``info`` holds ``reward_miss``, ``reward_off_target`` and ``reward_on_target`` (summing to the
    reward), ``keeper_margin`` (NaN when the goal plane is not reached), ``delta``, ``t_f``,
    ``t_s`` (t_f / d_d), ``event`` (``ground``, ``ceiling``, ``goal_plane``), ``end_pos``,
    ``is_success`` and the flight's parameters.

    ## Episode end
    After one step. Success: the goal plane crossed in the frame and not saved (m > 0).

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: as specified in SPEC.md §9 (beyond the paper).
    """

    def __init__(self, engine: Engine | str = "fast", render_mode: str | None = None) -> None:
        super().__init__("shot", engine, render_mode)


class KickVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` kicks of a task flown in one engine call per ``step``.

    Every sub-environment's episode ends at every step; with same-step autoreset the returned
    observations are already the next states, the flown ones are in ``info["final_obs"]``,
    and every other ``info`` entry is an array over the sub-environments.
    """

    metadata: ClassVar[dict[str, Any]] = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, task: Task | str, num_envs: int = 1, engine: Engine | str = "fast") -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs} must be >= 1.")
        self.task = get_task(task) if isinstance(task, str) else task
        self.engine = self.task.engine(engine)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self.task)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._states = np.zeros((num_envs, self.task.obs_dim))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self._states = self.task.sample_states(self.np_random, self.num_envs)
        return self._states.astype(np.float32), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        outcome, _ = self.task.fly(self._states, actions, self.np_random, engine=self.engine)
        outcome = outcome.reshape(self.num_envs)
        info: dict[str, Any] = outcome_info(outcome)
        info["final_obs"] = self._states.astype(np.float32)
        self._states = self.task.sample_states(self.np_random, self.num_envs)
        ones = np.ones(self.num_envs, dtype=bool)
        return self._states.astype(np.float32), outcome.reward.astype(np.float64), ones, ~ones, info


class PassVectorEnv(KickVectorEnv):
    """``Pass-v0`` natively vectorized (``gym.make_vec("football_bench/Pass-v0", n)``)."""

    def __init__(self, num_envs: int = 1, engine: Engine | str = "fast") -> None:
        super().__init__("pass", num_envs, engine)


class ChipVectorEnv(KickVectorEnv):
    """``Chip-v0`` natively vectorized (``gym.make_vec("football_bench/Chip-v0", n)``)."""

    def __init__(self, num_envs: int = 1, engine: Engine | str = "fast") -> None:
        super().__init__("chip", num_envs, engine)


class ShotVectorEnv(KickVectorEnv):
    """``Shot-v0`` natively vectorized (``gym.make_vec("football_bench/Shot-v0", n)``)."""

    def __init__(self, num_envs: int = 1, engine: Engine | str = "fast") -> None:
        super().__init__("shot", num_envs, engine)
