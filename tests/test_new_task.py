"""A task added from this test module alone: one ``Task`` subclass and one scene, registered at run time,
goes through gymnasium, the evaluation, the command line, the leaderboard's checks and the renderer as
the built-in tasks do (every registry derives from ``TASKS``)."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from football_bench import constants as K
from football_bench import leaderboard as lb
from football_bench import suite
from football_bench.cli import main
from football_bench.envs import gym_env
from football_bench.evaluation import evaluate, read_result, task_spec, write_result
from football_bench.evaluation.report import format_result
from football_bench.kicks import HeuristicAgent
from football_bench.physics import Event, FlightParams, FlightResult
from football_bench.render import SceneRenderer
from football_bench.tasks import (
    TASKS,
    EndView,
    KickLaw,
    Outcome,
    Outline,
    Pose,
    Task,
    TaskEvent,
    get_task,
    kick_to_action,
    register_task,
)

SUCCESS_M = 3.0
SCENE = f"""<mujoco model="scene_target">
  <option timestep="0.02" integrator="RK4" gravity="0 0 -9.81" density="0" viscosity="0"/>
  <worldbody>
    <light pos="0 0 30" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="60 60 0.1" rgba="0.22 0.5 0.22 1"/>
    <body name="target" mocap="true">
      <geom type="cylinder" size="{SUCCESS_M} 0.01" rgba="1 0.2 0.2 1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <include file="{K.BALL_XML}"/>
</mujoco>
"""


class TargetTask(Task):
    """Land the ball within 3 m of a target on the ground, 10-20 m away from the take-off at the origin."""

    doc = """``football_bench/Target-v0``: land the ball near a target on the ground (a test's task)."""
    name, version, id = "target", 0, "Target-v0"
    seed_key = 1001
    obs_names = ("x0", "y0", "z0", "x_t", "y_t")
    obs_low, obs_high = np.array([-1.0, -1.0, 0.0, -20.0, -20.0]), np.array([1.0, 1.0, 12.0, 20.0, 20.0])
    reliability_labels = ("near", "far")

    def __init__(self, scene_xml) -> None:
        self.scene_xml = scene_xml

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        u = rng.random((n, 2))
        d, theta = 10.0 + 10.0 * u[:, 0], 2 * np.pi * u[:, 1]
        return np.column_stack([np.zeros((n, 3)), d * np.cos(theta), d * np.sin(theta)])

    def planes(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((states.shape[0], 0)), np.zeros(0, dtype=bool)

    def outcome(self, states: np.ndarray, result: FlightResult, params: FlightParams) -> Outcome:
        miss = np.linalg.norm(result.end_pos_m[:, :2] - states[:, 3:5], axis=1)
        event = np.where(result.event == Event.GROUND, TaskEvent.GROUND, TaskEvent.CEILING)
        return Outcome(
            reward=-miss,
            terms={"miss": -miss},
            success=(event == TaskEvent.GROUND) & (miss < SUCCESS_M),
            event=event,
            end_pos_m=result.end_pos_m,
            t_f_s=result.t_f_s,
            t_s_spm=result.t_f_s / np.linalg.norm(states[:, 3:5], axis=1),
            delta=miss / np.linalg.norm(states[:, 3:5], axis=1),
            params=params.as_dict(),
        )

    def reliability_states(self) -> np.ndarray:
        return np.array([[0.0, 0.0, 0.0, 10.0, 0.0], [0.0, 0.0, 0.0, 0.0, 20.0]])

    def end_view(self, states: np.ndarray, outcome: Outcome) -> EndView:
        rel = outcome.end_pos_m[:, :2] - states[:, 3:5]
        return EndView(rel, np.ones(len(rel), dtype=bool), "x miss [m]", "y miss [m]", ((-8, 8), (-8, 8)))

    def outlines(self, state: np.ndarray | None = None) -> tuple[Outline, ...]:
        return (Outline("circle", (0.0, 0.0), (SUCCESS_M,)),)

    def scene_poses(self, state: np.ndarray, t_s: float, end_m: np.ndarray) -> dict[str, Pose]:
        return {"target": Pose((float(state[3]), float(state[4]), 0.0))}

    def kick_laws(self) -> dict[str, KickLaw]:
        return {"heuristic": lob}


def lob(obs: np.ndarray) -> np.ndarray:
    """A kick at 45 degrees with the vacuum range to the target (self-contained: the agent file below is
    this function's source)."""
    d = np.linalg.norm(obs[:, 3:5], axis=1, keepdims=True)
    horizontal = np.sqrt(9.81 * d / 2) * obs[:, 3:5] / d
    vel = np.column_stack([horizontal, np.linalg.norm(horizontal, axis=1)])
    return kick_to_action(vel, np.zeros_like(vel))


AGENT_FILE = f"""import numpy as np

from football_bench.tasks import kick_to_action

{inspect.getsource(lob)}

class Agent:
    name = "heuristic"

    def __init__(self, spec):  # the agent process knows the spec, not the test's registry
        pass

    def act(self, obs):
        return lob(np.asarray(obs, dtype=np.float64)).astype(np.float32)
"""


@pytest.fixture(scope="module")
def task(tmp_path_factory):
    scene = tmp_path_factory.mktemp("target") / "scene_target.xml"
    scene.write_text(SCENE)
    task = register_task(TargetTask(scene))
    yield task
    del TASKS[task.name]  # the registry is the process's: leave it as the other tests know it
    gym.registry.pop(f"football_bench/{task.id}")
    gym_env.env_class.cache_clear()
    gym_env.vector_env_class.cache_clear()


def test_registration_reaches_the_registry_and_refuses_clashes(task):
    assert get_task("Target-v0") is get_task("football_bench/Target-v0") is task
    with pytest.raises(ValueError, match="clashes with the registered Target-v0"):
        register_task(task)
    with pytest.raises(ValueError, match=r"the id <Name>-v<version>, e\.g\. Wrong-v0"):
        register_task(type("Wrong", (TargetTask,), {"name": "wrong"})(task.scene_xml))
    with pytest.raises(ValueError, match=r"unknown task 'aim'; known tasks: .*shot \(Shot-v0\), target \(Target-v0\)"):
        get_task("aim")


def test_gymnasium_makes_and_checks_it(task):
    env = gym.make("football_bench/Target-v0")
    assert type(env.unwrapped).__name__ == "TargetEnv" and type(env.unwrapped).__doc__ == task.doc
    check_env(env.unwrapped, skip_render_check=True)
    vec = gym.make_vec("football_bench/Target-v0", 8, vectorization_mode="vector_entry_point")
    vec.reset(seed=0)
    assert vec.step(vec.action_space.sample())[1].shape == (8,)


def test_the_dm_control_suite_loads_it(task):
    assert suite.ALL_TASKS[-1] == "Target-v0"
    env = suite.load("Target-v0", task_kwargs={"random": 0})
    state = np.array(list(env.reset().observation.values()))
    assert env.physics.moving_bodies() == ("target",) and env.physics.pose("target").pos == (*state[3:5], 0.0)
    last = env.step(lob(state[None])[0].astype(np.float32))
    end = env.physics.ball_position()
    assert last.reward == -np.linalg.norm(end[:2] - state[3:5]) and abs(end[2]) < 1e-9  # landed on the ground


def test_evaluation_command_line_and_leaderboard_take_it(task, tmp_path, capsys):
    """Evaluated in process and as an agent file through the command line (its ``--task`` choices come
    from the registry), reported, accepted by the leaderboard's checks and shown on its page."""
    agent = HeuristicAgent(task_spec(task))
    result = evaluate(agent, task, progress=False)
    assert result.task_id == "Target-v0" and result.metrics["R_r"]["labels"] == ["near", "far"]
    assert 0.1 < result.re < 1.0  # the vacuum lob falls short under drag, but not always by 3 m
    assert "the paper has no figures for this task" in format_result(result.doc)
    agent_file = tmp_path / "agent" / "lob.py"
    agent_file.parent.mkdir()
    agent_file.write_text(AGENT_FILE)
    out = tmp_path / "lob.json"
    assert main(["evaluate", str(agent_file), "--task", "target", "--out", str(out), "--quiet"]) == 0
    assert read_result(out)["metrics"] == result.metrics
    root = tmp_path / "board"
    (root / "entries").mkdir(parents=True)
    entry = lb.submit(write_result(result.doc, tmp_path / "r.json"), root)
    assert entry == root / "entries" / "target" / "heuristic.self.json"
    lb.check_result(read_result(entry), root)
    assert "## Target-v0 — self-reported" in lb.build_markdown(root)
    assert 'id="target-self"' in lb.build_site(root, tmp_path / "no-media")


def test_the_renderer_poses_its_scene(task, monkeypatch):
    env = gym.make("football_bench/Target-v0", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    before = env.render()
    env.step(lob(obs[None].astype(np.float64))[0].astype(np.float32))
    assert before.std() > 5 and not np.array_equal(before, env.render())
    renderer = SceneRenderer(task, 160, 120)
    state = task.reliability_states()[1]
    renderer.place(state, np.array([0.0, 0.0, 0.11]), 0.0, state[:3])
    np.testing.assert_allclose(renderer.data.xpos[renderer.model.body("target").id], [0.0, 20.0, 0.0])
    monkeypatch.setattr(task, "scene_poses", lambda *args: {"ball": Pose((0.0, 0.0, 1.0))})
    with pytest.raises(ValueError, match="poses the body 'ball', which is no mocap body of its scene"):
        renderer.place(state, state[:3], 0.0, state[:3])
    renderer.close()
