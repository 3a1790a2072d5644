"""Stable-Baselines3 plugs in without glue: its env checker, a few training steps, and the
two-line adapter of docs/submitting.md evaluated through the submission contract."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import TD3
from stable_baselines3.common.env_checker import check_env

import football_bench  # noqa: F401  (registers the ids)
from football_bench.cli import main
from football_bench.evaluation import read_result
from football_bench.tasks import TASKS


@pytest.mark.parametrize("env_id", [f"football_bench/{task.id}" for task in TASKS.values()])
def test_sb3_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, warn=True)


def test_sb3_model_trains_and_is_evaluated_through_the_contract(tmp_path):
    model = TD3(
        "MlpPolicy",
        gym.make("football_bench/Pass-v0"),
        learning_starts=64,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [32, 32]},
    )
    model.learn(total_timesteps=200)
    model.save(tmp_path / "td3_pass.zip")
    agent_file = tmp_path / "td3_pass.py"
    agent_file.write_text(
        "from stable_baselines3 import TD3\n\n\n"
        "class Agent:\n"
        "    def __init__(self, spec):\n"
        "        self.model = TD3.load(__file__.replace('.py', '.zip'), device='cpu')\n\n"
        "    def act(self, obs):\n"
        "        return self.model.predict(obs, deterministic=True)[0]\n"
    )
    out = tmp_path / "td3.json"
    assert main(["evaluate", str(agent_file), "--task", "pass", "--out", str(out), "--quiet"]) == 0
    doc = read_result(out)
    assert doc["agent"]["name"] == "td3_pass" and np.isfinite(doc["metrics"]["mean_reward"])
    assert len(doc["per_state"]["test"]["success"]) == 1000
