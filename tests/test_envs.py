"""The gymnasium and dm_env adapters: the libraries' own checkers, determinism, info (the vector env:
``tests/test_vector.py``)."""

from __future__ import annotations

import subprocess
import sys
import unittest

import gymnasium as gym
import numpy as np
import pytest
from dm_env import test_utils
from gymnasium.utils.env_checker import check_env

import football_bench  # noqa: F401  (registers the ids)
from football_bench.envs import env_id as gym_id
from football_bench.envs import gym_env
from football_bench.envs.dm_env_env import KickDmEnv
from football_bench.tasks import TASKS

IDS = [gym_id(task) for task in TASKS.values()]


def test_every_task_has_its_id_and_its_page():
    """The ids are registered from ``TASKS``; each env class's docstring is its task's page (``Task.doc``)."""
    assert IDS == ["football_bench/Pass-v0", "football_bench/Chip-v0", "football_bench/Shot-v0"]
    for task in TASKS.values():
        env = gym.make(gym_id(task)).unwrapped
        assert type(env).__name__ == f"{task.name.capitalize()}Env" and type(env).__doc__ == task.doc
        assert env.task is task
    with pytest.raises(AttributeError, match="no attribute 'ShootEnv'"):
        gym_env.__getattr__("ShootEnv")


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_one_step_episode_and_info(env_id):
    env = gym.make(env_id)
    obs, _ = env.reset(seed=11)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    obs2, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert terminated and not truncated
    np.testing.assert_array_equal(obs, obs2)
    terms = [v for k, v in info.items() if k.startswith("reward_")]
    assert sum(terms) == pytest.approx(reward)
    for key in (
        "delta",
        "t_f",
        "t_s",
        "event",
        "end_pos",
        "is_success",
        "air_density_kgpm3",
        "mass_kg",
        "radius_m",
        "ball_type",
    ):
        assert key in info
    with pytest.raises(RuntimeError, match="call reset"):
        env.unwrapped.step(env.action_space.sample())


@pytest.mark.parametrize("env_id", IDS)
def test_reset_seed_determinism(env_id):
    def episode(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        return obs, env.step(env.action_space.sample())[1]

    (obs_a, reward_a), (obs_b, reward_b) = episode(4), episode(4)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert reward_a == reward_b
    assert reward_a != episode(5)[1]


def test_reset_with_a_given_state():
    env = gym.make("football_bench/Chip-v0")
    state = [0.0, -20.0, 0.0, 2.0, 0.0, -10.85, 1.2]
    obs, _ = env.reset(seed=0, options={"state": state})
    np.testing.assert_allclose(obs, state, rtol=1e-6)
    with pytest.raises(ValueError, match="must be 1, 2 or 3"):
        env.reset(options={"state": [0.0, -20.0, 0.0, 5.0, 0.0, -10.85, 1.2]})


class PassDmEnvTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return KickDmEnv("pass", seed=0)


class ChipDmEnvTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return KickDmEnv("chip", seed=0)


class ShotDmEnvTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return KickDmEnv("shot", seed=0)


def test_dm_env_episode_is_one_step_with_zero_discount():
    env = KickDmEnv("pass", seed=1)
    first = env.reset()
    assert first.first() and first.reward is None
    last = env.step(np.zeros(6, dtype=np.float32))
    assert last.last() and last.discount == 0.0 and isinstance(last.reward, float)
    assert sum(v for k, v in env.last_info.items() if k.startswith("reward_")) == pytest.approx(last.reward)
    assert env.step(np.zeros(6, dtype=np.float32)).first()  # a step after LAST starts a new episode


def test_gym_render_rgb_array_renders_only_the_frame_it_returns(monkeypatch):
    from football_bench.render import SceneRenderer

    drawn = []
    frame = SceneRenderer.frame
    monkeypatch.setattr(SceneRenderer, "frame", lambda self, *a, **kw: drawn.append(1) or frame(self, *a, **kw))
    env = gym.make("football_bench/Chip-v0", render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    env.step(np.array([0.0, 16 / 34, 2 * 8 / 34 - 1, 0, 0, 0], dtype=np.float32))
    after = env.render()
    assert len(drawn) == 2  # one frame per call, not the kick's clip
    assert before.shape == after.shape == (480, 640, 3) and before.dtype == np.uint8
    assert before.std() > 5 and not np.array_equal(before, after)


def test_gym_render_rgb_array_list_is_the_whole_kick():
    """Every frame of the kick; its last is what ``rgb_array`` shows for the same kick."""
    kick = np.array([0.0, 0.5, -0.8, 0, 0, 0], dtype=np.float32)  # a low pass: a short clip
    env = gym.make("football_bench/Pass-v0", render_mode="rgb_array_list")
    env.reset(seed=2)
    _, _, _, _, info = env.step(kick)
    frames = env.render()
    assert len(frames) == int(np.floor((info["t_f"] + 0.6) * 30 + 1e-9)) + 1
    assert frames[0].shape == (480, 640, 3) and not np.array_equal(frames[0], frames[-1])
    last = gym.make("football_bench/Pass-v0", render_mode="rgb_array")
    last.reset(seed=2)
    last.step(kick)
    np.testing.assert_array_equal(last.render(), frames[-1])


def test_the_adapters_are_exported():
    """Every adapter from ``football_bench.envs``; dm_env's and SB3's load on first use."""
    from football_bench import envs
    from football_bench.envs import dm_env_env, sb3_vec_env

    assert envs.KickDmEnv is dm_env_env.KickDmEnv and envs.KickSb3VecEnv is sb3_vec_env.KickSb3VecEnv
    assert envs.KickEnv is gym_env.KickEnv and envs.KickVectorEnv is gym_env.KickVectorEnv
    assert all(getattr(envs, name) is not None for name in envs.__all__)
    with pytest.raises(AttributeError, match="no attribute 'KickEnvs'"):
        envs.KickEnvs  # noqa: B018


@pytest.mark.slow
def test_importing_the_package_loads_neither_sb3_nor_dm_env():
    code = "import sys, football_bench.envs; print(sorted({'stable_baselines3', 'dm_env', 'torch'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
