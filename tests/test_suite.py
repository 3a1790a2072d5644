"""The dm_control suite: every task loads as a ``control.Environment`` over its scene's physics, passes dm_env's
checks, scores its kicks as the gymnasium environment does, and shows (and renders) the end of each flight."""

from __future__ import annotations

import unittest

import gymnasium as gym
import numpy as np
import pytest
from dm_control.rl import control
from dm_env import test_utils

from football_bench import constants as K
from football_bench import suite
from football_bench.envs.dm_control_env import KickPhysics, KickTask
from football_bench.tasks import TASKS

IDS = [task.id for task in TASKS.values()]
KICK = np.array([0.1, 0.6, 0.1, 0.0, 0.0, 0.2], dtype=np.float32)


def test_all_tasks_are_the_registry_and_each_loads():
    assert suite.ALL_TASKS == tuple(IDS)
    for task_id in suite.ALL_TASKS:
        env = suite.load(task_id)
        assert isinstance(env, control.Environment)
        assert isinstance(env.physics, KickPhysics) and isinstance(env.task, KickTask)
        assert env.task.task.id == task_id and env.physics.task.scene_xml == env.task.task.scene_xml
    with pytest.raises(ValueError, match="unknown task 'aim'; known tasks"):
        suite.load("aim")


for _task in TASKS.values():  # dm_env's own checks, one test case per task

    def _make(self: unittest.TestCase, task_id: str = _task.id) -> control.Environment:
        return suite.load(task_id, task_kwargs={"random": 0})

    _name = f"Test{_task.name.capitalize()}SuiteEnvironment"
    globals()[_name] = type(
        _name, (test_utils.EnvironmentTestMixin, unittest.TestCase), {"make_object_under_test": _make}
    )


@pytest.mark.parametrize("task_id", IDS)
def test_the_scene_shows_the_take_off_and_the_end_of_the_kick(task_id):
    """Before the kick the ball rests on the take-off point and the moving bodies stand as the task poses them
    at time 0; after it the ball is at the flight's end and the time is the flight time."""
    env = suite.load(task_id, task_kwargs={"random": 1})
    first = env.reset()
    physics, task = env.physics, env.task.task
    state = np.array(list(first.observation.values()))
    np.testing.assert_array_equal(physics.named.data.xpos[K.BALL_BODY], state[:3])
    assert physics.ball_velocity().tolist() == [0.0] * 3 and physics.time() == 0.0
    for body, pose in task.scene_poses(state, 0.0, state[:3]).items():
        assert body in physics.moving_bodies()
        np.testing.assert_allclose(physics.pose(body).pos, pose.pos, atol=1e-12)
    last = env.step(KICK)
    assert last.last() and last.discount == 0.0 and last.reward == physics.outcome.reward[0]
    end = physics.outcome.end_pos_m[0]
    np.testing.assert_array_equal(physics.named.data.xpos[K.BALL_BODY], end)
    np.testing.assert_array_equal(env.task.last_info["end_pos"], end)
    assert physics.time() == physics.outcome.t_f_s[0] > 0.0


@pytest.mark.slow  # about 1 s a task, most of it opening the GL context
@pytest.mark.parametrize("task_id", IDS)
def test_a_render_shows_the_end_of_the_kick(task_id):
    env = suite.load(task_id, task_kwargs={"random": 1})
    env.reset()
    before = env.physics.render(120, 160, camera_id="side")
    env.step(KICK)
    after = env.physics.render(120, 160, camera_id="side")
    assert after.shape == (120, 160, 3) and after.std() > 5 and not np.array_equal(before, after)


def test_a_physics_step_flies_a_kick_set_from_the_take_off_point():
    env = suite.load(IDS[0], task_kwargs={"random": 2})
    env.reset()
    with pytest.raises(RuntimeError, match="no kick to fly"):
        env.physics.step()
    elsewhere = np.array(list(env.reset().observation.values()))
    elsewhere[0] += 1.0
    _, kicks = env.task.task.kicks(elsewhere[None], KICK[None], np.random.default_rng())
    with pytest.raises(ValueError, match="one kick from the take-off point"):
        env.physics.kick(kicks)


@pytest.mark.slow
@pytest.mark.parametrize("task_id", IDS)
def test_rewards_and_end_points_equal_the_gymnasium_environments(task_id):
    """200 kicks from one seed: the same states, flights (parameters drawn in the same order), rewards, end
    points and ``info`` as the gymnasium environment on the MuJoCo engine; the ball ends where the flight did."""
    gym_env = gym.make(f"football_bench/{task_id}", engine="mujoco").unwrapped
    env = suite.load(task_id, task_kwargs={"random": 7}, environment_kwargs={"flat_observation": True})
    actions = np.random.default_rng(8).uniform(-1.0, 1.0, (200, 6)).astype(np.float32)
    obs, _ = gym_env.reset(seed=7)
    for i, action in enumerate(actions):
        if i:
            obs, _ = gym_env.reset()
        first = env.reset()
        np.testing.assert_array_equal(first.observation["observations"].astype(np.float32), obs)
        _, reward, _, _, info = gym_env.step(action)
        last = env.step(action)
        assert last.reward == reward, i
        assert env.task.last_info.keys() == info.keys()
        for key, value in info.items():
            np.testing.assert_array_equal(env.task.last_info[key], value, err_msg=f"kick {i}: {key}")
        np.testing.assert_array_equal(env.physics.named.data.xpos[K.BALL_BODY], info["end_pos"])
