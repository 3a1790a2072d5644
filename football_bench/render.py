"""Off-screen renders of kicks: MuJoCo's renderer through EGL (GPU or Mesa's software EGL),
with OSMesa as the fallback.

The scene files are what is drawn. The task places its scene's moving (mocap) bodies for a
state and flight time (``Task.scene_poses``); the ball follows the engine's recorded
trajectory, spinning with its decaying spin, with a fading trail. The camera frames the whole
flight and the scene's view sites (sites of group :data:`VIEW_SITE_GROUP`, e.g. a goal's
posts and a player's feet and head), where they stand at take-off and at the end. An overlay,
its text scaled to the picture, names the task and the state, the flight time, and at the end
the outcome, delta and the flight's duration.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from football_bench import constants as K
from football_bench.physics import constants as C
from football_bench.tasks import Outcome, Task

FPS = 30
HOLD_S = 0.6
"""The picture stays on the end of the flight this long."""
TRAIL = 24
"""Trail spheres (one per frame) behind the ball, fading out."""
CAMERAS = ("side", "behind", "top")
CAMERA_FOVY_DEG = 45.0
"""The cameras' vertical field of view."""
VIEW_SITE_GROUP = 5
"""A scene's sites of this group (hidden in the picture) mark what every render must frame."""
VIEW_MARGIN = 1.12
"""The framed points fill at most 1 / VIEW_MARGIN of the picture's width and height."""
OVERLAY_SHARE = 0.25
"""The overlay covers at most this share of the picture's height: lines that do not fit are left out."""
GL_PACKAGES = {"egl": "libegl1 libegl-mesa0 libgl1-mesa-dri", "osmesa": "libosmesa6"}


class RenderError(RuntimeError):
    """No off-screen GL context could be opened; the message names what to install."""


def _gl_help(backend: str) -> str:
    return (
        f"no off-screen OpenGL context could be opened (EGL, then OSMesa). Install the Debian packages "
        f"`{GL_PACKAGES['egl']}` for EGL or `{GL_PACKAGES['osmesa']}` for OSMesa (./setup.sh does both)."
    )


def _backends() -> list[str]:
    """Off-screen backends to try, in order: MUJOCO_GL's choice, then EGL, then OSMesa."""
    first = os.environ.get("MUJOCO_GL", "egl").lower()
    return list(dict.fromkeys([b for b in (first, "egl", "osmesa") if b in GL_PACKAGES]))


def _open_renderer(model: mujoco.MjModel, width: int, height: int) -> tuple[mujoco.Renderer, str]:
    """A renderer on the first off-screen backend that opens.

    MuJoCo picks its GL backend once, when it is first imported; a program that imported
    mujoco before MUJOCO_GL was set would get GLFW, which needs a display. So the backend's
    context class is chosen here explicitly for each try.
    """
    import importlib

    from mujoco.rendering.classic import gl_context

    chosen = gl_context.GLContext
    failures = []
    try:
        for backend in _backends():
            try:
                gl_context.GLContext = importlib.import_module(f"mujoco.{backend}").GLContext
                return mujoco.Renderer(model, height, width), backend
            except Exception as exc:  # missing libraries raise ImportError, OSError or mujoco errors
                failures.append(f"{backend}: {type(exc).__name__}: {exc}")
    finally:
        gl_context.GLContext = chosen
    raise RenderError(_gl_help(_backends()[0]) + " Tried " + "; ".join(failures))


@dataclass(frozen=True)
class Camera:
    """A free camera: look-at point [m], distance [m], azimuth and elevation [deg]."""

    lookat: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float


def camera_axes(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's free camera's unit axes (forward, right, up) for its azimuth and elevation [deg]."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    forward = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([math.sin(a), -math.cos(a), 0.0])
    return forward, right, np.cross(right, forward)


def camera_for(
    name: str,
    start: np.ndarray,
    end: np.ndarray,
    frame: np.ndarray | None = None,
    aspect: float = 4 / 3,
    fovy_deg: float = CAMERA_FOVY_DEG,
) -> Camera:
    """``side`` (broadcast view across the kick, which runs left to right), ``behind`` (from behind the ball
    along the kick) or ``top`` (top-down), at the distance that frames take-off, end and the points ``frame``
    ``(k, 3)`` [m] in a picture of ``aspect`` (width / height) with a vertical field of view ``fovy_deg``."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    d = end[:2] - start[:2]
    heading = math.degrees(math.atan2(d[1], d[0])) if np.linalg.norm(d) > 1e-6 else 90.0
    angles = {"side": (heading + 90.0, -22.0), "behind": (heading, -14.0), "top": (heading + 90.0, -89.0)}
    if name not in angles:
        raise ValueError(f"unknown camera {name!r}; choose one of {CAMERAS}.")
    azimuth, elevation = angles[name]
    points = np.vstack([start, end, *([] if frame is None else [np.asarray(frame, float).reshape(-1, 3)])])
    forward, right, up = camera_axes(azimuth, elevation)
    x, y = points @ right, points @ up
    lookat = 0.5 * (x.min() + x.max()) * right + 0.5 * (y.min() + y.max()) * up + (points @ forward).mean() * forward
    rel = points - lookat
    t = math.tan(math.radians(fovy_deg) / 2)
    # A point at depth (rel . forward + distance) is in the picture while |rel . right| <= depth t aspect.
    distance = max(
        float(np.max(VIEW_MARGIN * np.abs(rel @ right) / (t * aspect) - rel @ forward)),
        float(np.max(VIEW_MARGIN * np.abs(rel @ up) / t - rel @ forward)),
        3.0,
    )
    return Camera(tuple(float(v) for v in lookat), distance, azimuth, elevation)


@dataclass(frozen=True)
class Kick:
    """One kick to draw: the state, the recorded ``(t, x, y, z)`` track, the take-off spin, the caption
    (task and agent, the state) and the outcome's text (shown at the end)."""

    state: np.ndarray
    track: np.ndarray
    spin0: np.ndarray
    caption: tuple[str, str]
    verdict: str

    def overlay_lines(self, t_s: float) -> list[str]:
        """The overlay at flight time ``t_s``, most telling line first after the title: the outcome
        only once the flight has ended."""
        t_end = float(self.track[-1, 0])
        status = f"{self.verdict} (end)" if t_s >= t_end else f"t = {t_s:.2f} s"
        return [self.caption[0], status, self.caption[1]]


def kicks_from_outcome(
    task: Task, states: np.ndarray, spins: np.ndarray, outcome: Outcome, tracks: list[np.ndarray], agent_name: str
) -> list[Kick]:
    """Drawable kicks from a recorded ``task.fly`` (one flight per state)."""
    kicks = []
    for i, state in enumerate(states):
        # The task may end a flight before the engine did (a wall breach): draw up to the task's end.
        t_f = float(outcome.t_f_s[i, 0])
        track = tracks[i][tracks[i][:, 0] < t_f]
        track = np.vstack([track, [[t_f, *outcome.end_pos_m[i, 0]]]])
        verdict = "SUCCESS" if outcome.success[i, 0] else "miss"
        state_text = ", ".join(f"{n}={v:.1f}" for n, v in zip(task.obs_names, state, strict=True) if n != "z0")
        kicks.append(
            Kick(
                state,
                track,
                spins[i],
                (f"{task.id} | agent {agent_name}", state_text),
                f"{verdict}: {outcome.event_names()[i, 0]}, delta {outcome.delta[i, 0]:.3f}, flight {t_f:.2f} s",
            )
        )
    return kicks


def pose_scene(
    task: Task,
    model: mujoco.MjModel,
    data: mujoco.MjData,
    state: np.ndarray,
    ball_m: np.ndarray,
    t_s: float,
    end_m: np.ndarray,
    quat: np.ndarray | None = None,
) -> None:
    """Pose the task's moving bodies in its scene (``model``, ``data``) for ``state`` at flight time ``t_s`` of a
    flight that ends at ``end_m``, and put the ball centre at ``ball_m`` (orientation ``quat``, else upright)."""
    for body, pose in task.scene_poses(state, t_s, end_m).items():
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        if body_id < 0 or model.body_mocapid[body_id] < 0:
            raise ValueError(
                f"{task.id} poses the body {body!r}, which is no mocap body of its scene "
                f'{task.scene_xml.name}; give the scene that body (mocap="true") or pose another.'
            )
        mocap = int(model.body_mocapid[body_id])
        data.mocap_pos[mocap], data.mocap_quat[mocap] = pose.pos, pose.quat
    ball_qpos = model.jnt_qposadr[model.body(K.BALL_BODY).jntadr[0]]
    data.qpos[ball_qpos : ball_qpos + 3] = ball_m
    data.qpos[ball_qpos + 3 : ball_qpos + 7] = [1, 0, 0, 0] if quat is None else quat
    mujoco.mj_forward(model, data)


class SceneRenderer:
    """Draws one task's scene at ``width`` x ``height`` pixels."""

    def __init__(self, task: Task, width: int = 640, height: int = 480) -> None:
        self.task, self.width, self.height = task, width, height
        self.model = mujoco.MjModel.from_xml_path(str(task.scene_xml))
        self.model.vis.global_.fovy = CAMERA_FOVY_DEG
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, height)
        self.data = mujoco.MjData(self.model)
        self.renderer, self.backend = _open_renderer(self.model, width, height)

    def close(self) -> None:
        self.renderer.close()

    def place(
        self, state: np.ndarray, ball_m: np.ndarray, t_s: float, end_m: np.ndarray, quat: np.ndarray | None = None
    ) -> None:
        """:func:`pose_scene` on this renderer's scene."""
        pose_scene(self.task, self.model, self.data, state, ball_m, t_s, end_m, quat)

    def view_points(self) -> np.ndarray:
        """Where the scene's view sites (group :data:`VIEW_SITE_GROUP`) are as last placed, ``(k, 3)`` [m]."""
        return self.data.site_xpos[self.model.site_group == VIEW_SITE_GROUP].copy()

    def camera(self, name: str, state: np.ndarray, track: np.ndarray) -> Camera:
        """Camera ``name`` framing the flight ``track`` (rows of t, x, y, z) from ``state`` and the view sites
        at take-off and at the end (this places the scene's bodies)."""
        t_end, end = float(track[-1, 0]), track[-1, 1:4]
        seen = []
        for t in (0.0, t_end):
            self.place(state, track[0, 1:4], t, end)
            seen.append(self.view_points())
        return camera_for(name, track[0, 1:4], end, np.vstack([track[:, 1:4], *seen]), self.width / self.height)

    def frame(self, camera: Camera, trail: np.ndarray | None = None) -> np.ndarray:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = camera.lookat
        cam.distance, cam.azimuth, cam.elevation = camera.distance, camera.azimuth, camera.elevation
        self.renderer.update_scene(self.data, camera=cam)
        if trail is not None:
            scene = self.renderer.scene
            for k, point in enumerate(trail[::-1]):
                if scene.ngeom >= scene.maxgeom:
                    break
                alpha = 0.85 * (1.0 - k / max(len(trail), 1))
                mujoco.mjv_initGeom(
                    scene.geoms[scene.ngeom],
                    mujoco.mjtGeom.mjGEOM_SPHERE,
                    np.array([0.09, 0, 0]),
                    point,
                    np.eye(3).ravel(),
                    np.array([1.0, 0.85, 0.2, alpha], dtype=np.float32),
                )
                scene.ngeom += 1
        return self.renderer.render().copy()


def _ball_quat(spin0: np.ndarray, t: float) -> np.ndarray:
    """Orientation after spinning about the fixed axis of ``spin0`` with |w| decaying as exp(-eta t)."""
    w = float(np.linalg.norm(spin0))
    if w == 0.0:
        return np.array([1.0, 0, 0, 0])
    angle = w * (1.0 - math.exp(-C.SPIN_DECAY_PER_S * t)) / C.SPIN_DECAY_PER_S
    axis = spin0 / w
    return np.array([math.cos(angle / 2), *(math.sin(angle / 2) * axis)])


def _overlay(frame: np.ndarray, lines: Sequence[str]) -> np.ndarray:
    """``frame`` with ``lines`` on a dark band at its top, the text sized to the picture (the longest line
    fits its width where it can) and lines left out from the end where the band would cover more
    than :data:`OVERLAY_SHARE` of it."""
    from PIL import Image, ImageDraw, ImageFont

    h, w = frame.shape[:2]
    size = max(7, min(h // 32, int(w / (0.6 * max(len(line) for line in lines)))))
    font = ImageFont.load_default(size=size)
    step, pad = size + 3, max(2, size // 3)
    lines = lines[: max(1, int((OVERLAY_SHARE * h - 2 * pad) // step))]
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    draw.rectangle([0, 0, w, 2 * pad + step * len(lines)], fill=(0, 0, 0, 140))
    for i, line in enumerate(lines):
        draw.text((pad + 2, pad + step * i), line, fill=(255, 255, 255, 255), font=font)
    return np.asarray(image)


def kick_clip(
    renderer: SceneRenderer, kick: Kick, camera: str = "side", fps: int = FPS, last_only: bool = False
) -> list[np.ndarray]:
    """Frames of one kick in real time: take-off to end, then ``HOLD_S`` on the end (``last_only``: the
    final frame alone, the only one rendered)."""
    track = kick.track
    t_end = float(track[-1, 0])
    times = np.arange(0.0, t_end + HOLD_S + 1e-9, 1.0 / fps)
    cam = renderer.camera(camera, kick.state, track)
    lift = np.array([0.0, 0.0, C.NOMINAL_RADIUS_M])  # ball centre at z = 0 means touching the grass
    positions = np.column_stack([np.interp(np.minimum(times, t_end), track[:, 0], track[:, j]) for j in (1, 2, 3)])
    positions = np.maximum(positions + lift * (positions[:, 2:3] <= 0), positions)
    frames = []
    for i in range(len(times) - 1 if last_only else 0, len(times)):
        t = times[i]
        tf = min(t, t_end)
        renderer.place(kick.state, positions[i], tf, track[-1, 1:4], _ball_quat(kick.spin0, tf))
        trail = positions[max(0, i - TRAIL) : i]
        frame = renderer.frame(cam, trail if len(trail) else None)
        frames.append(_overlay(frame, kick.overlay_lines(tf)))
    return frames


def montage(clips: list[list[np.ndarray]]) -> list[np.ndarray]:
    """Tile clips in a near-square grid; shorter clips hold their last frame."""
    n = len(clips)
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    length = max(len(c) for c in clips)
    h, w, _ = clips[0][0].shape
    out = []
    for f in range(length):
        canvas = np.zeros((rows * h, cols * w, 3), dtype=np.uint8)
        for k, clip in enumerate(clips):
            r, c = divmod(k, cols)
            canvas[r * h : (r + 1) * h, c * w : (c + 1) * w] = clip[min(f, len(clip) - 1)]
        out.append(canvas)
    return out


MEDIA_SUFFIXES = (".mp4", ".gif", ".png")
STILL_SUFFIX = ".png"
"""The still picture: the last frame alone."""


def check_media_path(path: str | Path) -> Path:
    """``path`` if it names a supported output, else a ``ValueError`` (before any rendering)."""
    path = Path(path)
    if path.suffix.lower() not in MEDIA_SUFFIXES:
        raise ValueError(f"{path}: unsupported output {path.suffix!r}; use .mp4, .gif or .png.")
    return path


def write_media(frames: list[np.ndarray], path: str | Path, fps: int = FPS) -> Path:
    """``.mp4`` (H.264 through imageio-ffmpeg), ``.gif``, or ``.png`` (the last frame)."""
    import imageio.v3 as iio

    path = check_media_path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix == STILL_SUFFIX:
        iio.imwrite(path, frames[-1])
    elif suffix == ".gif":
        iio.imwrite(path, np.stack(frames), duration=1000 / fps, loop=0)
    elif suffix == ".mp4":
        iio.imwrite(path, np.stack(frames), fps=fps, codec="libx264", macro_block_size=8, plugin="FFMPEG")
    return path


def render_kicks(
    task: Task,
    agent: Any,
    agent_name: str,
    *,
    seed: int = 0,
    n_states: int = 1,
    camera: str = "side",
    width: int = 640,
    height: int = 480,
    engine: str = "mujoco",
    last_only: bool = False,
) -> list[np.ndarray]:
    """Frames of ``n_states`` kicks of ``agent`` from states drawn with ``seed`` (tiled when several);
    ``last_only``: the final frame alone, the only one rendered (a still picture)."""
    from football_bench.evaluation.contract import call_act
    from football_bench.tasks import action_to_kick

    if camera not in CAMERAS:
        raise ValueError(f"unknown camera {camera!r}; choose one of {CAMERAS}.")
    rng = np.random.default_rng(seed)
    states = task.sample_states(rng, n_states)
    actions = call_act(agent, states, agent_name)
    outcome, flights = task.fly(states, actions, rng, engine=engine, record=True)
    kicks = kicks_from_outcome(task, states, action_to_kick(actions)[1], outcome, flights.trajectories, agent_name)
    if n_states > 1:
        cols = math.ceil(math.sqrt(n_states))
        width, height = width // cols, height // math.ceil(n_states / cols)
        width, height = width - width % 8, height - height % 8
    renderer = SceneRenderer(task, width, height)
    try:
        clips = [kick_clip(renderer, kick, camera, last_only=last_only) for kick in kicks]
    finally:
        renderer.close()
    return clips[0] if n_states == 1 else montage(clips)


_RENDERERS: dict[str, SceneRenderer] = {}


def env_frames(task: Task, kick: dict[str, Any] | None, state: np.ndarray, last_only: bool = False) -> list[np.ndarray]:
    """For the gymnasium adapter: the last kick's frames (``last_only``: its final frame), or the take-off
    scene before any kick."""
    renderer = _RENDERERS.get(task.name) or _RENDERERS.setdefault(task.name, SceneRenderer(task))
    if kick is None:
        s = np.asarray(state, dtype=float)
        renderer.place(s, s[:3] + [0, 0, C.NOMINAL_RADIUS_M], 0.0, s[:3])
        cam = camera_for("side", s[:3], s[:3] + [0, 10, 0], renderer.view_points(), renderer.width / renderer.height)
        return [renderer.frame(cam)]
    from football_bench.tasks import action_to_kick

    outcome = kick["outcome"]
    spin = action_to_kick(kick["action"])[1][0]
    (drawable,) = kicks_from_outcome(
        task, kick["state"][None], spin[None], outcome.reshape(1, 1), kick["flight"].trajectories, "gymnasium"
    )
    return kick_clip(renderer, drawable, last_only=last_only)
