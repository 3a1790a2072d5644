"""Off-screen frames of the task scenes (MuJoCo's renderer through EGL, or OSMesa).

The scene files are what is drawn: the task state places the runner or the wall (mocap
bodies) and the ball; a recorded flight moves the ball (and the runner) over time.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from football_bench import constants as K
from football_bench.physics import constants as C
from football_bench.tasks import Task

GL_HELP = (
    "no OpenGL context could be opened for off-screen rendering (MUJOCO_GL={gl}). Install Mesa's EGL "
    "(Debian: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) or OSMesa (libosmesa6, then MUJOCO_GL=osmesa); "
    "./setup.sh installs both."
)


@dataclass
class Camera:
    """A free camera: look-at point [m], distance [m], azimuth and elevation [deg]."""

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float


class SceneRenderer:
    """Draws one task's scene at ``width`` x ``height`` pixels."""

    def __init__(self, task: Task, width: int = 640, height: int = 480) -> None:
        self.task = task
        self.model = mujoco.MjModel.from_xml_path(str(task.scene_xml))
        self.data = mujoco.MjData(self.model)
        try:
            self.renderer = mujoco.Renderer(self.model, height, width)
        except Exception as exc:  # mujoco raises several kinds when no GL backend loads
            raise RuntimeError(GL_HELP.format(gl=os.environ.get("MUJOCO_GL"))) from exc
        self._ball_qpos = self.model.jnt_qposadr[self.model.body(K.BALL_BODY).jntadr[0]]

    def place(self, state: np.ndarray, ball_m: np.ndarray, t_s: float = 0.0) -> None:
        """Set the task parts for ``state`` at flight time ``t_s`` and the ball centre at ``ball_m``."""
        m, d = self.model, self.data
        if self.task.name == "pass":
            runner = m.body_mocapid[m.body(K.RUNNER_BODY).id]
            d.mocap_pos[runner] = [state[3] * t_s, state[4] * t_s, 0.0]
        else:
            wall = m.body_mocapid[m.body(K.WALL_BODY).id]
            d.mocap_pos[wall] = [state[4], state[5], 0.0]
        d.qpos[self._ball_qpos : self._ball_qpos + 3] = ball_m
        d.qpos[self._ball_qpos + 3 : self._ball_qpos + 7] = [1, 0, 0, 0]
        mujoco.mj_forward(m, d)

    def frame(self, camera: Camera) -> np.ndarray:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = camera.lookat
        cam.distance, cam.azimuth, cam.elevation = camera.distance, camera.azimuth, camera.elevation
        self.renderer.update_scene(self.data, camera=cam)
        return self.renderer.render().copy()


def side_camera(state: np.ndarray, end_m: np.ndarray) -> Camera:
    """A broadcast side view framing the take-off point and the end point."""
    start = np.asarray(state[:3], dtype=float)
    mid = 0.5 * (start + np.asarray(end_m, dtype=float))
    span = max(float(np.linalg.norm(end_m[:2] - start[:2])), 8.0)
    return Camera((mid[0], mid[1], 1.5), 1.1 * span + 6.0, 0.0, -18.0)


_RENDERERS: dict[str, SceneRenderer] = {}


def kick_frames(task: Task, kick: dict[str, Any] | None, state: np.ndarray | None = None) -> np.ndarray:
    """One RGB frame ``(480, 640, 3)``: the last kick's end (or, before any kick, ``state`` at take-off)."""
    renderer = _RENDERERS.get(task.name) or _RENDERERS.setdefault(task.name, SceneRenderer(task))
    if kick is None:
        s = np.asarray(state, dtype=float)
        ball, t = s[:3] + [0, 0, C.NOMINAL_RADIUS_M], 0.0
        end = s[:3] + [0.0, 10.0, 0.0]
    else:
        s = kick["state"]
        end = kick["outcome"].end_pos_m[0]
        ball, t = end, float(kick["outcome"].t_f_s[0])
    renderer.place(s, ball, t)
    return renderer.frame(side_camera(s, end))
