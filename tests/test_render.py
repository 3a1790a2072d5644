"""Off-screen renders (headless EGL): clip size and length, moving ball, files that read back, plots."""

from __future__ import annotations

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest

from football_bench.cli import main
from football_bench.constants import AGENTS_DIR
from football_bench.evaluation import evaluate
from football_bench.evaluation.contract import task_spec
from football_bench.kicks import HeuristicAgent
from football_bench.plots import evaluation_plots
from football_bench.render import FPS, HOLD_S, SceneRenderer, camera_for, render_kicks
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
