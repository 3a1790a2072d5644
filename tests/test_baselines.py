"""The SB3 baselines: the vector-env adapter, the paper's two PPO learning rates, run directories,
resume, seeded determinism, acting weights evaluated through the submission contract, bad configs."""

from __future__ import annotations

import csv
import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import pytest
import torch

from football_bench.algorithms.baselines import (
    ALGORITHMS,
    CRITIC_PREFIXES,
    BaselineConfig,
    BaselineRun,
    BoxScaler,
    train_baseline,
)
from football_bench.algorithms.policy import policy_agent
from football_bench.cli import main
from football_bench.envs.gym_env import KickVectorEnv
from football_bench.envs.sb3_vec_env import KickSb3VecEnv
from football_bench.evaluation import read_result, task_spec
from football_bench.tasks import get_task
from tests.events import scalars

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def tiny(algorithm: str, **kw) -> BaselineConfig:
    """A config of the algorithm's file, shrunk to seconds: small networks, few states."""
    config = BaselineConfig.for_algorithm(
        algorithm, **{"task": "pass", "total_samples": 768, "eval_every_samples": 256, **kw}
    )
    sb3 = dict(config.sb3)
    if algorithm == "ppo":
        sb3.update(n_steps=16, batch_size=64, n_epochs=2)
    else:
        sb3.update(learning_starts=128, gradient_steps=2, batch_size=64, buffer_size=2_000)
    return dataclasses.replace(config, n_envs=16, hidden=[32, 32], n_validation_states=50, sb3=sb3)


def curve(run_dir) -> list[tuple[str, ...]]:
    with open(run_dir / "curve.csv") as f:
        return [(r["samples"], r["val_re"], r["val_reward"]) for r in csv.DictReader(f)]


def test_sb3_vec_env_is_the_native_vector_env():
    """Same seed, same actions: the adapter returns what KickVectorEnv does, flown states as terminal obs."""
    ours, native = KickSb3VecEnv("pass", 8), KickVectorEnv("pass", 8)
    ours.seed(3)
    obs = ours.reset()
    native_obs, _ = native.reset(seed=3)
    np.testing.assert_array_equal(obs, native_obs)
    actions = np.random.default_rng(0).uniform(-1, 1, (8, 6)).astype(np.float32)
    ours.step_async(actions)
    next_obs, reward, done, infos = ours.step_wait()
    native_next, native_reward, *_, native_info = native.step(actions)
    np.testing.assert_array_equal(next_obs, native_next)
    np.testing.assert_allclose(reward, native_reward, rtol=1e-6)
    assert done.all() and reward.dtype == np.float32
    np.testing.assert_array_equal(np.stack([i["terminal_observation"] for i in infos]), obs)
    assert [i["is_success"] for i in infos] == list(native_info["final_info"]["is_success"])
    with pytest.raises(RuntimeError, match="step_async"):
        ours.step_wait()


def test_box_scaler_maps_the_bounds_onto_unit_box():
    space = KickSb3VecEnv("chip", 1).observation_space
    scaler = BoxScaler(space)
    low, high = torch.as_tensor(space.low), torch.as_tensor(space.high)
    np.testing.assert_allclose(scaler(torch.stack([low, high])).numpy(), [[-1] * 7, [1] * 7], atol=1e-6)


def test_ppo_keeps_the_papers_two_learning_rates(tmp_path):
    config = tiny("ppo")
    assert config.sb3["learning_rate"] == 5e-6 and config.critic_lr_factor == 2.0  # Table 4: 5e-6 and 1e-5
    run = BaselineRun(config, tmp_path, resume=False, progress=False)
    run.train()
    actor, critic = run.model.policy.optimizer.param_groups
    assert actor["lr"] == pytest.approx(5e-6) and critic["lr"] == pytest.approx(1e-5)
    value_params = {id(p) for p in run.model.policy.value_net.parameters()}
    assert value_params <= {id(p) for p in critic["params"]}
    assert not value_params & {id(p) for p in actor["params"]}


def test_paper_settings_of_ddpg():
    config = BaselineConfig.for_algorithm("ddpg")
    assert (config.sb3["learning_rate"], config.sb3["gamma"], config.sb3["tau"]) == (1e-4, 0.9, 0.01)
    assert config.hidden == [512, 384]


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_baseline_run_is_evaluated_through_the_contract(algorithm, tmp_path):
    run_dir = tmp_path / algorithm
    summary = train_baseline(tiny(algorithm), run_dir, progress=False)
    for name in ("config.json", "curve.csv", "curve.png", "checkpoint.zip", "policy.pt", "summary.json"):
        assert (run_dir / name).is_file(), name
    assert summary["samples"] >= 768 and summary["algorithm"] == algorithm and summary["network_params"] > 0
    assert [int(r[0]) for r in curve(run_dir)][:4] == [0, 256, 512, 768]
    # SB3's logger wrote TensorBoard's event files: the validation points and SB3's own training values
    logged = scalars(run_dir / "tensorboard")
    assert [step for step, _ in logged["validation/Re"]] == [int(r[0]) for r in curve(run_dir)]
    assert "validation/mean_reward" in logged and "train/learning_rate" in logged, sorted(logged)
    saved = torch.load(run_dir / "policy.pt", weights_only=True)
    assert saved["algorithm"] == algorithm and not any(k.startswith(CRITIC_PREFIXES) for k in saved["state_dict"])
    # the acting network alone acts exactly as the trained model does
    task = get_task("pass")
    agent = policy_agent(run_dir / "policy.pt", task_spec(task))
    states = task.sample_states(np.random.default_rng(1), 64).astype(np.float32)
    model = BaselineRun(tiny(algorithm), run_dir, resume=True, progress=False).model
    np.testing.assert_allclose(agent.act(states), model.predict(states, deterministic=True)[0], atol=1e-6)
    out = tmp_path / "result.json"
    assert main(["evaluate", str(run_dir / "policy.pt"), "--task", "pass", "--out", str(out), "--quiet"]) == 0
    recorded = read_result(out)["agent"]
    assert recorded["training_samples"] == summary["samples"] and recorded["name"] == algorithm
    # The result records the policy itself, not the agent file written for it.
    assert Path(recorded["file"]) == (run_dir / "policy.pt").resolve()
    assert recorded["sha256"] == hashlib.sha256((run_dir / "policy.pt").read_bytes()).hexdigest()


def test_baseline_is_seeded_and_resumes(tmp_path):
    config = tiny("td3")
    train_baseline(config, tmp_path / "a", progress=False)
    train_baseline(config, tmp_path / "b", progress=False)
    assert curve(tmp_path / "a") == curve(tmp_path / "b")  # same seed and config, same learning curve
    train_baseline(dataclasses.replace(config, total_samples=512), tmp_path / "r", progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        train_baseline(config, tmp_path / "r", progress=False)
    with pytest.raises(ValueError, match=r"other settings \(hidden\)"):
        train_baseline(dataclasses.replace(config, hidden=[16]), tmp_path / "r", resume=True, progress=False)
    resumed = train_baseline(config, tmp_path / "r", resume=True, progress=False)
    assert resumed["samples"] >= 768
    assert curve(tmp_path / "r")[:3] == curve(tmp_path / "a")[:3]  # the part before the interruption is kept
    assert len(curve(tmp_path / "r")) == len(curve(tmp_path / "a"))


def test_bad_baseline_configs(tmp_path):
    with pytest.raises(ValueError, match="unknown baseline 'a2c'"):
        BaselineConfig(algorithm="a2c")
    with pytest.raises(ValueError, match=r"\[sb3\] may not set \['seed'\]"):
        BaselineConfig(sb3={"seed": 3})
    bad = tmp_path / "bad.toml"
    bad.write_text('algorithm = "ddpg"\nlearning_rate = 0.1\n')
    with pytest.raises(ValueError, match=r"unknown baseline settings \['learning_rate'\]"):
        BaselineConfig.from_toml(bad)
    assert main(["train", "ppo", "--task", "pass", "--config", str(tmp_path / "none.toml")]) == 1
    ddpg = tmp_path / "ddpg.toml"
    ddpg.write_text('algorithm = "ddpg"\n')
    assert main(["train", "td3", "--task", "pass", "--config", str(ddpg), "--out", str(tmp_path / "r")]) == 1
    assert main(["train", "td3", "--task", "pass", "--k", "1", "--out", str(tmp_path / "r")]) == 1
