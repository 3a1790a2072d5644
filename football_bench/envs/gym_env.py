"""Gymnasium adapters: one-step episodes of a task, single and natively vectorized.

Each task of ``TASKS`` has its own pair of classes, made from the task on first use:
``<Name>Env`` (its docstring is the task's page, ``Task.doc``) and ``<Name>VectorEnv``, e.g.
``football_bench.envs.gym_env.ShotEnv``; the gymnasium ids point at them.
"""

from __future__ import annotations

import functools
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from football_bench.envs.info import outcome_info, single
from football_bench.physics import Engine
from football_bench.tasks import ACTION_DIM, TASKS, Task, get_task


def _spaces(task: Task) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(task.obs_low.astype(np.float32), task.obs_high.astype(np.float32), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, (ACTION_DIM,), dtype=np.float32)
    return obs, act


class KickEnv(gym.Env[np.ndarray, np.ndarray]):
    """A task as a gymnasium environment: ``reset()`` draws a take-off state, ``step(a)`` flies
    the kick once with fresh physical parameters and ends the episode. Each task's own class
    (:func:`env_class`) carries its page; ``docs/tasks.md`` has the equations.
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
        self._frames: list[np.ndarray] | None = None
        """The render of the scene as it is now (in the env's one render mode): drawn once per kick."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Draw a state; ``options={"state": s}`` sets one instead (checked against the task)."""
        super().reset(seed=seed)
        if options and "state" in options:
            self._state = self.task.check_states(options["state"])[0]
        else:
            self._state = self.task.sample_states(self.np_random, 1)[0]
        self._shown, self.last_kick, self._frames = self._state, None, None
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
        self._frames = None
        return state.astype(np.float32), float(outcome.reward[0]), True, False, single(outcome_info(outcome))

    def render(self) -> np.ndarray | list[np.ndarray] | None:
        """``rgb_array``: the last frame of the last kick (before a kick: the take-off scene), the only
        frame rendered; ``rgb_array_list``: every frame of the last kick, in real time at ``render_fps``.
        Each is drawn once per kick: calling again until the next step or reset returns copies of it."""
        if self.render_mode is None:
            return None
        from football_bench.render import env_frames  # the renderer needs off-screen GL (EGL/OSMesa)

        if self._shown is None:
            raise RuntimeError(f"{self.task.id}: call reset() before render().")
        last_only = self.render_mode == "rgb_array"
        if self._frames is None:
            self._frames = env_frames(self.task, self.last_kick, self._shown, last_only=last_only)
        frames = [f.copy() for f in self._frames]
        return frames[-1] if last_only else frames


RENDER_TILES = 4
"""Sub-environments a vector env's ``render()`` shows side by side: the first ones."""


def with_masks(info: dict[str, Any], num_envs: int) -> dict[str, Any]:
    """Gymnasium's vector ``info`` layout for entries that every sub-environment has: each ``key`` beside
    a ``_key`` mask, all true (what ``VectorEnv._add_info`` builds, without its loop over the
    sub-environments; ``tests/test_vector.py`` checks the two agree)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        out[key] = with_masks(value, num_envs) if isinstance(value, dict) else value
        out[f"_{key}"] = np.ones(num_envs, dtype=np.bool_)
    return out


def _autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    try:
        return AutoresetMode(mode)
    except ValueError:
        choices = ", ".join(f"{m.name} ({m.value!r})" for m in AutoresetMode)
        raise ValueError(f"autoreset_mode={mode!r}; choose one of {choices}.") from None


class KickVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` kicks of a task flown in one engine call per ``step``; every sub-environment's
    episode ends at every step.

    ``autoreset_mode`` (``metadata["autoreset_mode"]``, Gymnasium's vector autoreset API):

    - ``SAME_STEP`` (the default): a step returns the next states already, the flown ones in
      ``info["final_obs"]`` and the kicks' ``info`` in ``info["final_info"]``. With one-step
      episodes every step is a kick; the other modes spend every other step, or a ``reset()``,
      on drawing the next states.
    - ``NEXT_STEP``: a step returns the flown states with ``terminated``; the next step draws new
      states (reward 0, not terminated, the actions ignored), as ``SyncVectorEnv`` does.
    - ``DISABLED``: a step returns the flown states; call ``reset()`` (or
      ``reset(options={"reset_mask": ended})``) before the next step.

    Every ``info`` entry is an array over the sub-environments with its ``_key`` mask.
    ``render_mode="rgb_array"``: ``render()`` tiles the last frames of the last kicks of the first
    :data:`RENDER_TILES` sub-environments (before a kick, their take-off scenes).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "autoreset_mode": AutoresetMode.SAME_STEP,
        "render_modes": ["rgb_array"],
        "render_fps": 30,
    }

    def __init__(
        self,
        task: Task | str,
        num_envs: int = 1,
        engine: Engine | str = "fast",
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        render_mode: str | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs} must be >= 1.")
        self.task = get_task(task) if isinstance(task, str) else task
        self.engine = self.task.engine(engine)
        self.num_envs = num_envs
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode={render_mode!r}; supported: {self.metadata['render_modes']} or None.")
        self.render_mode = render_mode
        self.single_observation_space, self.single_action_space = _spaces(self.task)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._states: np.ndarray | None = None
        self._ended = np.zeros(num_envs, dtype=np.bool_)
        self._kicks: list[dict[str, Any]] | None = None
        self._picture: np.ndarray | None = None
        """The last ``render()``, kept until the next step or reset."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        """Draw every sub-environment's state, or with ``options={"reset_mask": mask}`` those where
        ``mask`` (a bool array over the sub-environments) is true."""
        super().reset(seed=seed)
        mask = self._reset_mask(options)
        if mask is None or self._states is None:
            self._states = self.task.sample_states(self.np_random, self.num_envs)
            self._ended[:] = False
        else:
            self._states[mask] = self.task.sample_states(self.np_random, int(mask.sum()))
            self._ended[mask] = False
        self._kicks = self._picture = None
        return self._states.astype(np.float32), {}

    def _reset_mask(self, options: dict[str, Any] | None) -> np.ndarray | None:
        if not options or "reset_mask" not in options:
            return None
        mask = np.asarray(options["reset_mask"])
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
            raise ValueError(
                f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) with a true entry; "
                f"got {mask.dtype} {mask.shape}."
            )
        left = self._ended & ~mask
        if self.autoreset_mode is AutoresetMode.NEXT_STEP and left.any() and not left.all():
            raise ValueError(
                "NEXT_STEP resets the sub-environments together (their one-step episodes end together): "
                "reset_mask must hold every ended sub-environment or none."
            )
        return mask

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._states is None:
            raise RuntimeError(f"{self.task.id}: call reset() before step().")
        if self._ended.any():
            if self.autoreset_mode is AutoresetMode.DISABLED:
                ended = np.flatnonzero(self._ended).tolist()
                raise RuntimeError(
                    f"{self.task.id}: autoreset is DISABLED and sub-environments {ended} ended; "
                    "call reset() or reset(options={'reset_mask': ended}) before step()."
                )
            return self._autoreset()
        flown = self._states
        outcome, flight = self.task.fly(
            flown, actions, self.np_random, engine=self.engine, record=self.render_mode is not None
        )
        outcome = outcome.reshape(self.num_envs)
        if self.render_mode is not None:
            self._picture = None
            self._kicks = [
                {
                    "state": flown[i],
                    "action": np.asarray(actions[i]),
                    "outcome": outcome.reshape(self.num_envs, 1).row(i),
                    "flight": flight.with_trajectories([flight.trajectories[i]]),
                }
                for i in range(min(self.num_envs, RENDER_TILES))
            ]
        info: dict[str, Any] = outcome_info(outcome)
        if self.autoreset_mode is AutoresetMode.SAME_STEP:
            self._states = self.task.sample_states(self.np_random, self.num_envs)
            info = {"final_obs": flown.astype(np.float32), "final_info": info}
        else:
            self._ended[:] = True
        ones = np.ones(self.num_envs, dtype=np.bool_)
        obs = self._states.astype(np.float32)
        return obs, outcome.reward.astype(np.float64), ones, ~ones, with_masks(info, self.num_envs)

    def _autoreset(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """NEXT_STEP's step after a kick: new states for the ended sub-environments, nothing flown."""
        self.reset(options={"reset_mask": self._ended.copy()})
        none = np.zeros(self.num_envs, dtype=np.bool_)
        return self._states.astype(np.float32), np.zeros(self.num_envs), none, none.copy(), {}

    def render(self) -> np.ndarray | None:
        """The last frames of the first sub-environments' last kicks, tiled (see the class); drawn once
        per step."""
        if self.render_mode is None:
            return None
        from football_bench.render import env_frames, montage  # the renderer needs off-screen GL (EGL/OSMesa)

        if self._states is None:
            raise RuntimeError(f"{self.task.id}: call reset() before render().")
        if self._picture is None:
            if self._kicks is None:
                frames = [env_frames(self.task, None, s) for s in self._states[:RENDER_TILES]]
            else:
                frames = [env_frames(self.task, kick, kick["state"], last_only=True) for kick in self._kicks]
            self._picture = montage(frames)[0]
        return self._picture


def class_name(task: Task, kind: str = "Env") -> str:
    """The name of a task's class: ``<Name>Env`` or ``<Name>VectorEnv``."""
    return f"{task.name.capitalize()}{kind}"


@functools.cache
def env_class(name: str) -> type[KickEnv]:
    """The gymnasium environment class of the task ``name``, its docstring the task's page."""
    task = get_task(name)

    def __init__(self: KickEnv, engine: Engine | str = "fast", render_mode: str | None = None) -> None:
        KickEnv.__init__(self, task, engine, render_mode)

    return type(class_name(task), (KickEnv,), {"__init__": __init__, "__doc__": task.doc, "__module__": __name__})


@functools.cache
def vector_env_class(name: str) -> type[KickVectorEnv]:
    """The natively vectorized gymnasium class of the task ``name``."""
    task = get_task(name)

    def __init__(
        self: KickVectorEnv,
        num_envs: int = 1,
        engine: Engine | str = "fast",
        autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP,
        render_mode: str | None = None,
    ) -> None:
        KickVectorEnv.__init__(self, task, num_envs, engine, autoreset_mode, render_mode)

    doc = f"""``{task.id}`` natively vectorized (``gym.make_vec("football_bench/{task.id}", n)``)."""
    attrs = {"__init__": __init__, "__doc__": doc, "__module__": __name__}
    return type(class_name(task, "VectorEnv"), (KickVectorEnv,), attrs)


def __getattr__(name: str) -> type:
    """``<Name>Env`` and ``<Name>VectorEnv`` of every registered task, as attributes of this module (what
    the gymnasium ids' entry points and pickle look up)."""
    for task in TASKS.values():
        if name == class_name(task):
            return env_class(task.name)
        if name == class_name(task, "VectorEnv"):
            return vector_env_class(task.name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
