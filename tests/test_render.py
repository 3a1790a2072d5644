"""Off-screen renders (headless EGL): clip size and length, moving ball, files that read back, plots."""

from __future__ import annotations

import gymnasium as gym
import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

from football_bench.cli import main
from football_bench.constants import AGENTS_DIR
from football_bench.evaluation import evaluate
from football_bench.evaluation.contract import task_spec
from football_bench.kicks import HeuristicAgent
from football_bench.plots import evaluation_plots
from football_bench.render import (
    CAMERAS,
    FPS,
    HOLD_S,
    OVERLAY_SHARE,
    Kick,
    SceneRenderer,
    _overlay,
    camera_for,
    kicks_from_outcome,
    render_kicks,
)
from football_bench.tasks import TASKS, get_task, kick_to_action

AGENTS = AGENTS_DIR


class Chipper:
    """Chips at the goal over the wall (0.8 s of horizontal travel)."""

    def act(self, obs):
        vel = np.column_stack([-obs[:, 0:2] / 1.25, np.full(len(obs), 8.0)])
        return kick_to_action(vel, np.zeros_like(vel)).astype(np.float32)


@pytest.fixture(scope="module")
def clip():
    task = get_task("chip")
    return task, render_kicks(task, Chipper(), "chipper", seed=3, width=320, height=240)


def test_clip_size_length_and_motion(clip):
    task, frames = clip
    assert all(f.shape == (240, 320, 3) and f.dtype == np.uint8 for f in frames)
    rng = np.random.default_rng(3)
    states = task.sample_states(rng, 1)
    out, _ = task.fly(states, Chipper().act(states), rng, engine="mujoco")
    expected = len(np.arange(0.0, out.t_f_s[0, 0] + HOLD_S + 1e-9, 1.0 / FPS))
    assert len(frames) == expected
    changed = np.abs(frames[0].astype(int) - frames[-1].astype(int)).sum(axis=2) > 30
    assert changed.sum() > 50  # the ball (and its trail) moved: the clip is not a constant picture
    assert len({f.tobytes() for f in frames}) > len(frames) // 2


def test_ball_moves_in_the_image():
    task = get_task("pass")
    renderer = SceneRenderer(task, 320, 240)
    state = np.array([0.0, -20.0, 0.0, 0.0, 0.0])
    cam = camera_for("side", state[:3], np.array([0.0, 0.0, 0.0]))
    renderer.place(state, np.array([0.0, -20.0, 0.11]), 0.0, np.zeros(3))
    first = renderer.frame(cam)
    renderer.place(state, np.array([0.0, -2.0, 3.0]), 1.0, np.zeros(3))
    last = renderer.frame(cam)
    renderer.close()
    changed_first = np.argwhere(np.abs(first.astype(int) - last.astype(int)).sum(axis=2) > 60)
    assert len(changed_first) > 0
    # The pixels that changed form two blobs (the ball's old and new place) far apart on screen.
    spread = changed_first.max(axis=0) - changed_first.min(axis=0)
    assert spread.max() > 40


@pytest.mark.parametrize(
    "suffix", [pytest.param(".mp4", marks=pytest.mark.slow), pytest.param(".gif", marks=pytest.mark.slow), ".png"]
)
def test_render_cli_writes_files_that_read_back(tmp_path, suffix):
    out = tmp_path / f"kick{suffix}"
    assert (
        main(
            [
                "render",
                str(AGENTS / "heuristic.py"),
                "--task",
                "pass",
                "--seed",
                "1",
                "--out",
                str(out),
                "--width",
                "320",
                "--height",
                "240",
            ]
        )
        == 0
    )
    data = iio.imread(out, index=None) if suffix != ".png" else iio.imread(out)[None]
    assert data.shape[-3:-1] == (240, 320)
    if suffix != ".png":
        assert data.shape[0] > 20


@pytest.mark.slow
def test_montage_tiles_several_kicks(tmp_path):
    frames = render_kicks(get_task("chip"), Chipper(), "chipper", seed=0, n_states=4, width=320, height=240)
    assert frames[0].shape == (240, 320, 3)


def test_unknown_camera_and_output_are_refused(tmp_path, capsys):
    assert main(["render", str(AGENTS / "heuristic.py"), "--task", "pass", "--out", str(tmp_path / "k.avi")]) == 1
    assert "use .mp4, .gif or .png" in capsys.readouterr().err
    with pytest.raises(ValueError, match="unknown camera"):
        camera_for("drone", np.zeros(3), np.ones(3))


def test_the_keeper_dives_in_the_render():
    """The renderer moves the scene's keeper (mocap ``keeper/keeper``, its origin his hands' centre) as
    Shot-v0 has him dive: standing at (x_k, 0, 1) until 0.25 s, then straight towards the ball's goal-plane
    point until his 1 m reach covers it, rolled towards it; and he shows in the picture."""
    task = get_task("shot")
    renderer = SceneRenderer(task, 320, 240)
    keeper = renderer.model.body("keeper/keeper").id
    state, end = np.array([0.0, -20.0, 0.0, 0.5]), np.array([-3.0, 0.0, 2.0])
    cam = camera_for("behind", state[:3], end)
    ball = np.array([0.0, -20.0, 0.11])  # the ball stays put: only the keeper moves between the frames
    renderer.place(state, ball, 0.25, end)
    np.testing.assert_allclose(renderer.data.xpos[keeper], [0.5, 0.0, 1.0])
    standing = renderer.frame(cam)
    renderer.place(state, ball, 0.5, end)
    offset = end - [0.5, 0.0, 1.0]
    np.testing.assert_allclose(renderer.data.xpos[keeper], [0.5, 0.0, 1.0] + 1.0 * offset / np.linalg.norm(offset))
    renderer.place(state, ball, 3.0, end)
    assert np.linalg.norm(renderer.data.xpos[keeper] - end) == pytest.approx(1.0)
    up = renderer.data.xmat[keeper].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(up, offset / np.linalg.norm(offset), atol=1e-9)  # rolled towards the ball
    dived = renderer.frame(cam)
    renderer.close()
    assert (np.abs(standing.astype(int) - dived.astype(int)).sum(axis=2) > 60).sum() > 200


@pytest.mark.parametrize("name", list(TASKS))
def test_every_task_renders(name):
    """Its scene with its bodies posed, before and at the end of the heuristic's kick (one frame each)."""
    task = get_task(name)
    env = gym.make(f"football_bench/{task.id}", render_mode="rgb_array")
    obs, _ = env.reset(seed=1)
    before = env.render()
    env.step(HeuristicAgent(task_spec(task)).act(obs[None])[0])
    after = env.render()
    assert before.std() > 5 and not np.array_equal(before, after)


def test_evaluation_plots(tmp_path):
    for name in TASKS:
        result = evaluate(Chipper(), name, progress=False)
        paths = evaluation_plots(get_task(name), result, tmp_path)
        for p in paths:
            image = iio.imread(p)
            assert image.shape[0] > 200 and image.std() > 10


def test_osmesa_backend_renders_too():
    import os
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from football_bench.render import SceneRenderer, camera_for\n"
        "from football_bench.tasks import get_task\n"
        "r = SceneRenderer(get_task('pass'), 160, 120)\n"
        "r.place(np.array([0., -20, 0, 0, 0]), np.array([0, -20, 0.11]), 0.0, np.zeros(3))\n"
        "f = r.frame(camera_for('side', np.array([0, -20, 0.]), np.zeros(3)))\n"
        "r.close()\n"
        "print(r.backend, f.shape, round(float(f.std()), 1))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": "osmesa"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    backend, *_, std = out.stdout.split()
    assert backend == "osmesa" and float(std) > 5, out.stderr[-2000:]


def test_missing_gl_names_the_packages(monkeypatch):
    import football_bench.render as render

    monkeypatch.setattr(render, "_backends", lambda: ["egl"])
    monkeypatch.setattr(render.mujoco, "Renderer", lambda *a, **k: (_ for _ in ()).throw(OSError("libEGL.so.1")))
    with pytest.raises(render.RenderError, match=r"libegl1 libegl-mesa0 libgl1-mesa-dri.*libosmesa6"):
        SceneRenderer(get_task("pass"), 64, 48)


@pytest.mark.slow
def test_a_still_renders_its_last_frame_only():
    """A PNG needs one frame: ``last_only`` renders only the end of the flight, with the outcome."""
    task = get_task("pass")
    (frame,) = render_kicks(task, HeuristicAgent(task_spec(task)), "heuristic", width=64, height=48, last_only=True)
    assert frame.shape == (48, 64, 3) and frame.std() > 5


def _band_rows(frame: np.ndarray) -> int:
    """Rows of the overlay's dark band over a white picture."""
    return int((frame[:, :, 0].mean(axis=1) < 200).sum())


def test_the_overlay_scales_with_the_picture():
    """Its text grows with the picture, and in a small tile (a 2 x 2 montage of 320 x 240) it keeps to a
    quarter of the tile, the outcome line kept, the state line left out."""
    lines = ["Chip-v0 | agent heuristic", "SUCCESS: goal_plane, delta 0.105, flight 0.62 s (end)", "x0=5.5, y0=-22.3"]
    big = _overlay(np.full((480, 640, 3), 255, np.uint8), lines)
    tile = _overlay(np.full((120, 160, 3), 255, np.uint8), lines)
    assert _band_rows(big) <= OVERLAY_SHARE * 480 and _band_rows(tile) <= OVERLAY_SHARE * 120
    assert _band_rows(big) > 2 * _band_rows(tile)
    blank = _overlay(np.full((120, 160, 3), 255, np.uint8), lines[:2])
    assert np.array_equal(tile, blank)  # the third line did not fit the tile


def test_the_outcome_shows_only_at_the_end():
    track = np.array([[0.0, 0.0, -20.0, 0.0], [0.5, 0.0, -10.0, 2.0], [1.0, 0.0, 0.0, 1.0]])
    kick = Kick(np.zeros(4), track, np.zeros(3), ("Shot-v0 | agent a", "x0=0.0"), "SUCCESS: goal_plane")
    for t in (0.0, 0.5, 0.99):
        assert not any("SUCCESS" in line for line in kick.overlay_lines(t))
        assert f"t = {t:.2f} s" in kick.overlay_lines(t)
    assert "SUCCESS: goal_plane (end)" in kick.overlay_lines(1.0)


def _in_picture(renderer: SceneRenderer, camera, points: np.ndarray) -> np.ndarray:
    """Whether ``points`` lie in the picture of ``camera``, by MuJoCo's own camera (its pose and frustum)."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = camera.lookat
    cam.distance, cam.azimuth, cam.elevation = camera.distance, camera.azimuth, camera.elevation
    renderer.renderer.update_scene(renderer.data, camera=cam)
    gl = renderer.renderer.scene.camera[0]
    forward, up = np.array(gl.forward), np.array(gl.up)
    rel = points - np.array(gl.pos)
    depth = rel @ forward
    half_h = (gl.frustum_top - gl.frustum_bottom) / 2 / gl.frustum_near
    half_w = half_h * renderer.width / renderer.height
    return (depth > 0) & (np.abs(rel @ np.cross(forward, up)) <= half_w * depth) & (np.abs(rel @ up) <= half_h * depth)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(TASKS))
def test_every_camera_frames_take_off_flight_and_scene(name):
    """Each camera of each task's scene shows the take-off, the whole flight, its end and every view site
    (a goal's posts and net, the players' feet and heads) at take-off and at the end."""
    task = get_task(name)
    renderer = SceneRenderer(task, 160, 120)
    rng = np.random.default_rng(5)
    states = np.vstack([task.reliability_states(), task.sample_states(rng, 3)])
    outcome, flights = task.fly(states, HeuristicAgent(task_spec(task)).act(states), rng, record=True)
    kicks = kicks_from_outcome(task, states, np.zeros((len(states), 3)), outcome, flights.trajectories, "h")
    try:
        for kick in kicks:
            for camera in CAMERAS:
                cam = renderer.camera(camera, kick.state, kick.track)
                seen = []
                for t in (0.0, float(kick.track[-1, 0])):
                    renderer.place(kick.state, kick.track[0, 1:4], t, kick.track[-1, 1:4])
                    seen.append(renderer.view_points())
                assert len(seen[0]) >= 2
                points = np.vstack([kick.track[:, 1:4], *seen])
                assert _in_picture(renderer, cam, points).all(), (camera, kick.state)
                assert not _in_picture(renderer, cam, points + [0.0, 0.0, 100.0]).any()  # the check can fail
    finally:
        renderer.close()


@pytest.mark.slow
def test_the_passer_stands_at_take_off_turned_to_the_kick():
    task = get_task("pass")
    renderer = SceneRenderer(task, 64, 48)
    passer = renderer.model.body("passer/passer").id
    state, end = np.array([-3.0, 20.0, 0.0, 2.0, 0.0]), np.array([1.0, 4.0, 0.0])
    renderer.place(state, state[:3], 0.0, end)
    np.testing.assert_allclose(renderer.data.xpos[passer], [-3.0, 20.0, 0.0])
    facing = renderer.data.xmat[passer].reshape(3, 3)[:, 0]  # his frame's +x is the kick's direction
    np.testing.assert_allclose(facing, [4.0, -16.0, 0.0] / np.hypot(4.0, 16.0), atol=1e-9)
    renderer.close()


@pytest.mark.slow
def test_rgb_array_is_drawn_once_per_kick(monkeypatch):
    """Rendering again after a kick returns the same picture without drawing it again; the next kick draws."""
    drawn = []
    frame = SceneRenderer.frame
    monkeypatch.setattr(SceneRenderer, "frame", lambda self, *a, **k: drawn.append(1) or frame(self, *a, **k))
    task = get_task("pass")
    env = gym.make(f"football_bench/{task.id}", render_mode="rgb_array")
    obs, _ = env.reset(seed=2)
    env.step(HeuristicAgent(task_spec(task)).act(obs[None])[0])
    first = env.render()
    assert np.array_equal(first, env.render()) and np.array_equal(first, env.render()) and len(drawn) == 1
    first[:] = 0  # a caller's copy: the kept picture is untouched
    assert env.render().std() > 5 and len(drawn) == 1
    obs, _ = env.reset()
    env.step(HeuristicAgent(task_spec(task)).act(obs[None])[0])
    env.render()
    assert len(drawn) == 2
