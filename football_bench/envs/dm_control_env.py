"""dm_control adapter: a task's scene as a ``Physics`` and the task as a ``base.Task`` (``football_bench.suite``).

The physics is the task's scene, composed with ``MjSpec`` (dm_control's own MJCF parser does not read MuJoCo
4's ``<model>`` assets) with the renderer's cameras added. One physics step is one whole flight: the kick
``before_step`` set, flown by the MuJoCo engine (the ``mujoco`` engine's code, with the paper's forces) and
scored by the task; the scene then shows the end of the flight.
"""

from __future__ import annotations

import functools
import os
from collections import OrderedDict
from pathlib import Path

# dm_control picks its GL backend once, on import: without a display GLFW cannot open, so default to
# EGL, the renderer's default (football_bench.render).
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.suite import base
from dm_env import specs

from football_bench import constants as K
from football_bench.envs.dm_env_env import kick_spec
from football_bench.envs.info import outcome_info, single
from football_bench.physics import FlightResult, Kicks, MujocoEngine
from football_bench.render import CAMERA_FOVY_DEG, CAMERAS, Camera, camera_axes, camera_for, pose_scene
from football_bench.tasks import Outcome, Pose, Task


@functools.cache
def _one_ball_engine(scene_xml: Path) -> MujocoEngine:
    """The MuJoCo engine of a scene that flies one ball (a step's kick), built once per scene."""
    return MujocoEngine(scene_xml=scene_xml, batch_size=1)


class KickPhysics(dm_mujoco.Physics):
    """A task's scene with the ball's and the moving bodies' named accessors. ``take_off`` sets the scene of a
    state, ``kick`` a kick from it; ``step`` flies the kick (whatever ``nstep``: a control step is one whole
    flight), scores it (``outcome``) and shows the task's end of the flight: the ball there with the engine's
    end velocity and spin, the task's bodies posed, ``data.time`` the flight time. The cameras ``side``,
    ``behind`` and ``top`` frame the take-off and the end (``render(camera_id="side")``)."""

    task: Task
    engine: MujocoEngine
    flight: FlightResult | None
    """The last step's flight (None until the kick of this episode flew)."""
    outcome: Outcome | None
    """The last step's outcome, shape ``(1,)`` (None until the kick of this episode flew)."""

    @classmethod
    def from_task(cls, task: Task) -> KickPhysics:
        """The physics of ``task``'s scene, its flights in a one-ball MuJoCo engine of the same scene."""
        spec = mujoco.MjSpec.from_file(str(task.scene_xml))
        for name in CAMERAS:
            spec.worldbody.add_camera(name=name, fovy=CAMERA_FOVY_DEG)
        physics = cls.from_model(wrapper.MjModel(spec.compile()))
        physics.task, physics.engine = task, _one_ball_engine(task.scene_xml)
        physics.take_off(task.obs_low)
        return physics

    def ball_position(self) -> np.ndarray:
        """The ball centre [m]."""
        return self.named.data.xpos[K.BALL_BODY].copy()

    def ball_velocity(self) -> np.ndarray:
        """The ball's velocity [m/s], world frame."""
        return self.named.data.qvel[K.BALL_BODY][:3].copy()

    def ball_spin(self) -> np.ndarray:
        """The ball's angular velocity [rad/s], world frame (MuJoCo keeps a free joint's in the body frame)."""
        return self.named.data.xmat[K.BALL_BODY].reshape(3, 3) @ self.named.data.qvel[K.BALL_BODY][3:]

    def moving_bodies(self) -> tuple[str, ...]:
        """The names of the scene's mocap bodies: those the task poses (a wall, a keeper, a runner ...)."""
        m = self.model.ptr
        return tuple(m.body(b).name for b in range(m.nbody) if m.body_mocapid[b] >= 0)

    def pose(self, body: str) -> Pose:
        """Where the scene's body ``body`` is (e.g. one of :meth:`moving_bodies`)."""
        return Pose(tuple(self.named.data.xpos[body].tolist()), tuple(self.named.data.xquat[body].tolist()))

    def take_off(self, state: np.ndarray) -> None:
        """The scene of ``state`` before the kick: the ball at rest on the take-off point."""
        self._state, self._kicks, self.flight, self.outcome = state, None, None, None
        self._show(0.0, state[:3], np.zeros(6))

    def kick(self, kicks: Kicks) -> None:
        """Set the kick (one, from the take-off point) that the next :meth:`step` flies; the ball takes its
        take-off velocity and spin."""
        if len(kicks) != 1 or not np.array_equal(kicks.pos0_m[0], self._state[:3]):
            raise ValueError(f"{self.task.id}: a step flies one kick from the take-off point {self._state[:3]}.")
        self._kicks = kicks
        self.named.data.qvel[K.BALL_BODY] = np.concatenate([kicks.vel0_mps[0], kicks.omega0_radps[0]])

    def step(self, nstep: int = 1) -> None:
        if self._kicks is None:
            raise RuntimeError(f"{self.task.id}: no kick to fly; kick() sets one (the task's before_step does).")
        kicks, self._kicks = self._kicks, None
        self.flight = self.engine.fly_kicks(kicks)
        self.outcome = self.task.outcome(self._state[None], self.flight, kicks.params)
        self._show(float(self.outcome.t_f_s[0]), self.outcome.end_pos_m[0], self.flight.end_state[0, 3:])

    def _show(self, t_s: float, ball_m: np.ndarray, qvel: np.ndarray) -> None:
        """The scene at flight time ``t_s`` with the ball centre at ``ball_m`` (and there the flight's end,
        for the bodies that react to it), ``qvel`` its velocity and spin (world frame; upright ball)."""
        self.named.data.qvel[K.BALL_BODY] = qvel
        self.data.time = t_s
        for name in CAMERAS:
            pos, quat = _camera_pose(camera_for(name, self._state[:3], ball_m))
            self.named.model.cam_pos[name], self.named.model.cam_quat[name] = pos, quat
        pose_scene(self.task, self.model.ptr, self.data.ptr, self._state, ball_m, t_s, ball_m)


class KickTask(base.Task):
    """A task of the suite as a dm_control task: ``initialize_episode`` draws a state and shows its scene,
    ``before_step`` turns the action into the kick (with its flight's physical parameters), the physics step
    flies it, and the episode ends with the task's reward and discount 0. Observations: the task's state,
    one entry per name (``Task.obs_names``); ``flat_observation=True`` gives the gymnasium observation.

    ``random`` seeds a ``np.random.Generator`` (the task's samplers draw from one): the same seed gives the
    same states and flights as the gymnasium environment's ``reset(seed=...)``. ``last_info`` is the last
    kick's ``info`` as the gymnasium and dm_env adapters give it."""

    def __init__(self, task: Task, random: int | np.random.Generator | None = None) -> None:
        super().__init__()
        self._random = np.random.default_rng(random)
        self.task = task
        self._state = task.obs_low.copy()  # until the first episode: observation_spec infers from it
        self.last_info: dict[str, object] | None = None

    def initialize_episode(self, physics: KickPhysics) -> None:
        self._state, self.last_info = self.task.sample_states(self.random, 1)[0], None
        physics.take_off(self._state)
        super().initialize_episode(physics)

    def before_step(self, action: np.ndarray, physics: KickPhysics) -> None:
        _, kicks = self.task.kicks(self._state[None], np.asarray(action)[None], self.random)
        physics.kick(kicks)

    def after_step(self, physics: KickPhysics) -> None:
        if physics.outcome is not None:
            self.last_info = single(outcome_info(physics.outcome))

    def action_spec(self, physics: KickPhysics) -> specs.BoundedArray:
        return kick_spec()

    def get_observation(self, physics: KickPhysics) -> OrderedDict[str, np.ndarray]:
        return OrderedDict((name, np.asarray(v)) for name, v in zip(self.task.obs_names, self._state, strict=True))

    def get_reward(self, physics: KickPhysics) -> float:
        return float(physics.outcome.reward[0])

    def get_termination(self, physics: KickPhysics) -> float:
        return 0.0


def _camera_pose(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """A fixed camera's position and orientation that see what the free camera ``camera`` (``render.Camera``)
    sees (MuJoCo's free camera: forward from azimuth and elevation, up in their vertical plane)."""
    forward, right, up = camera_axes(camera.azimuth, camera.elevation)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([right, up, -forward]).ravel())
    return np.asarray(camera.lookat) - camera.distance * forward, quat
