"""IRRL learns, in the style of Stable-Baselines3's identity tests; runs checkpoint and resume exactly."""

from __future__ import annotations

import copy
import csv
import dataclasses
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from football_bench.algorithms.irrl import IRRL, IRRLConfig, TensorReplay
from football_bench.algorithms.networks import Actor, ball_head
from football_bench.algorithms.policy import policy_agent
from football_bench.algorithms.problem import DeviceTaskProblem, TaskProblem, resolve_device
from football_bench.algorithms.train import format_summary, train_irrl, validate
from football_bench.cli import main
from football_bench.evaluation.contract import task_spec
from football_bench.kicks import CurlAgent
from football_bench.tasks import action_to_kick, chip_v0, get_task, kick_to_action, mirror_actions
from football_bench.tasks.xp import array_namespace
from tests.events import scalars


class NoisyTarget:
    """A one-step problem with a known optimum: reward -|a - a*(s)| + N(0, 0.1^2), with
    a*(s) = (0.5 s0, -0.4 s1, 0.3, 0, -0.2 s0 s1, 0.1); like the kicks' rewards, a cusp at the optimum."""

    obs_low, obs_high = np.array([-1.0, -1.0]), np.array([1.0, 1.0])

    @staticmethod
    def optimum(s):
        xp = array_namespace(s)
        z = xp.zeros(len(s))
        return xp.column_stack([0.5 * s[:, 0], -0.4 * s[:, 1], z + 0.3, z, -0.2 * s[:, 0] * s[:, 1], z + 0.1])

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.uniform(-1, 1, (n, 2))

    def score(self, states, actions, rng, repeats):
        dist = np.linalg.norm(actions - self.optimum(states), axis=1, keepdims=True)
        rewards = -dist + rng.normal(0.0, 0.1, (len(states), repeats))
        return rewards, np.repeat(dist < 0.1, repeats, axis=1)


class DeviceNoisyTarget(NoisyTarget):
    """:class:`NoisyTarget` on CPU tensors, drawn from torch generators: IRRL's device path."""

    device = torch.device("cpu")

    def sample_states(self, rng, n):
        return 2.0 * torch.rand((n, 2), generator=rng, dtype=torch.float64) - 1.0

    def score(self, states, actions, rng, repeats):
        dist = torch.linalg.vector_norm(actions - self.optimum(states), dim=1, keepdim=True)
        rewards = -dist + 0.1 * torch.randn((len(states), repeats), generator=rng, dtype=torch.float64)
        return rewards, (dist < 0.1).expand(-1, repeats)


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def small_config(**kw) -> IRRLConfig:
    base = dict(
        total_samples=8_000,
        states_per_iteration=128,
        critic_updates_per_iteration=32,
        batch_size=128,
        hidden=[64, 64],
        actor_lr=1e-3,
        critic_lr=1e-3,
        noise_start=0.3,
        noise_end=0.05,
        noise_decay_samples=8_000,
        warmup_samples=512,
        replay_size=20_000,
    )
    return IRRLConfig(**{**base, **kw})


@pytest.mark.parametrize("problem", [NoisyTarget(), DeviceNoisyTarget()], ids=["host", "device"])
@pytest.mark.parametrize("head", ["cube", "ball"])
def test_irrl_learns_a_noisy_one_step_problem(head, problem):
    # The optimum lies under both caps, so both heads reach it; on the host and on a (CPU) torch device.
    learner = IRRL(small_config(actor_head=head), problem)
    states = NoisyTarget().sample_states(np.random.default_rng(99), 500)
    before = np.sqrt(np.sum((learner.act(states) - problem.optimum(states)) ** 2, axis=1)).mean()
    while learner.samples < learner.config.total_samples:
        learner.iteration()
    after = np.sqrt(np.sum((learner.act(states) - problem.optimum(states)) ** 2, axis=1)).mean()
    assert before > 0.3
    assert after < 0.08, f"mean distance to the optimum {after:.3f}"


@pytest.mark.parametrize("problem", [NoisyTarget(), DeviceNoisyTarget()], ids=["host", "device"])
def test_same_seed_same_learning(problem):
    def run(seed):
        learner = IRRL(small_config(seed=seed, total_samples=2_048), problem)
        while learner.samples < 2_048:
            learner.iteration()
        return learner.act(np.array([[0.3, -0.6]]))

    np.testing.assert_array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))


def test_a_device_learner_keeps_its_loop_on_the_device_and_resumes_exactly():
    config = tiny_pass_config(critic_updates_per_iteration=4, actor_head="ball", spin_free_after_samples=512)
    problem = DeviceTaskProblem("pass", "cpu")
    learner = IRRL(config, problem)
    assert isinstance(learner.replay, TensorReplay)
    for _ in range(3):  # warm-up, then the actor with noise (spin held), then spin free
        stats = learner.iteration()
    assert np.isfinite(list(stats.values())).all() and -5.0 < stats["train_reward"] < 2.0
    assert learner.replay.a.device == problem.device and learner.replay.count == 768
    snapshot = copy.deepcopy(learner.state_dict())
    learner.iteration()
    resumed = IRRL(config, DeviceTaskProblem("pass", "cpu"))
    resumed.load_state_dict(snapshot)
    resumed.iteration()
    states = get_task("pass").sample_states(np.random.default_rng(4), 32)
    np.testing.assert_array_equal(resumed.act(states), learner.act(states))


def test_a_device_learner_folds_the_mirror_on_the_device():
    config = tiny_chip_config(start_agent="", mirror=True, states_per_iteration=256, warmup_samples=256)
    learner = IRRL(config, DeviceTaskProblem("chip", "cpu"))
    for _ in range(2):
        learner.iteration()
    stored = learner.replay.s[: learner.replay.count]
    assert learner.replay.count == 512 and not (stored[:, 3] == 3.0).any()  # dr = 3 folded onto dr = 1
    assert (stored[:, 3] == 1.0).any() and (stored[:, 3] == 2.0).any()


def test_torch_keeps_its_thread_count_through_the_fast_engine_flights_of_training():
    # A fresh process: numba's thread pool, launched by the first parallel flight, sets the OpenMP
    # runtime's thread count (torch's too) to NUMBA_NUM_THREADS. Training must keep torch's.
    code = (
        "import torch\n"
        "from football_bench.algorithms.irrl import IRRL, IRRLConfig\n"
        "from football_bench.algorithms.problem import TaskProblem\n"
        "config = IRRLConfig.for_task('pass', states_per_iteration=64, critic_updates_per_iteration=1, "
        "hidden=[8], warmup_samples=64)\n"
        "learner = IRRL(config, TaskProblem('pass'))\n"
        "before = torch.get_num_threads()\n"
        "learner.iteration(); learner.iteration()\n"
        "print(before, torch.get_num_threads())\n"
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "2"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["1", "1"], out.stdout + out.stderr


def test_cuda_without_a_gpu_is_refused_with_what_to_do(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("cpu") is None and resolve_device("auto") is None
    with pytest.raises(ValueError, match=r"sees no CUDA GPU.*--device cpu"):
        resolve_device("cuda")
    with pytest.raises(ValueError, match="choose cpu, cuda, cuda:N or auto"):
        resolve_device("tpu")
    args = ["train", "irrl", "--task", "pass", "--device", "cuda", "--out", str(tmp_path / "run"), "--quiet"]
    assert main(args) != 0
    assert "sees no CUDA GPU" in capsys.readouterr().err


def test_ball_head_gives_every_kick_under_the_caps_once():
    raw = torch.as_tensor(np.random.default_rng(0).normal(0.0, 3.0, (20_000, 6)), dtype=torch.float32)
    raw[:4] = torch.tensor([[40.0, 0, 0, 0, 0, 0], [0, 0, -40.0, 0, 0, 0], [0, 0, 40.0, 0, 0, 40.0], [0.0] * 6])
    raw.requires_grad_()
    action = ball_head(raw)
    action.sum().backward()
    assert torch.isfinite(raw.grad).all()
    a = action.detach().numpy().astype(np.float64)
    assert np.abs(a).max() <= 1.0
    v, w = action_to_kick(a)
    # No kick was rescaled to a cap: the action is the canonical one of its own kick.
    np.testing.assert_allclose(kick_to_action(v, w), a, atol=1e-5)
    np.testing.assert_allclose(v[3], [0.0, 0.0, 34.0 / (1.0 + np.exp(2.0))], atol=1e-5)  # raw 0: a 4 m/s hop
    assert np.linalg.norm(v, axis=1).max() > 0.999 * 34.0 and np.linalg.norm(w, axis=1).max() > 0.999 * 62.8
    assert v[:, 2].min() >= 0.0
    with pytest.raises(ValueError, match="unknown actor head 'sphere'"):
        Actor(np.zeros(2), np.ones(2), (8,), head="sphere")


def tiny_pass_config(**kw) -> IRRLConfig:
    """Pass-v0's config cut down to seconds: 256 states an iteration, 2 critic updates, 32-32 networks."""
    base = dict(
        states_per_iteration=256,
        critic_updates_per_iteration=2,
        eval_every_samples=512,
        n_validation_states=100,
        hidden=[32, 32],
        warmup_samples=256,
    )
    return IRRLConfig.for_task("pass", **{**base, **kw})


def test_spin_is_held_at_zero_until_it_is_freed():
    config = tiny_pass_config(spin_free_after_samples=768, actor_head="ball", critic_updates_per_iteration=8)
    learner = IRRL(config, TaskProblem("pass"))
    states = learner.problem.sample_states(np.random.default_rng(5), 64)
    for _ in range(3):  # 768 states: warm-up, then the actor with exploration noise
        learner.iteration()
        assert np.all(learner.act(states)[:, 3:] == 0.0)
    assert np.all(learner.replay.a[: learner.replay.count, 3:] == 0.0)
    assert np.abs(learner.replay.a[: learner.replay.count, :3]).max() > 0.5
    learner.iteration()  # spin is free: explored at once, learnt by the actor from here on
    assert np.abs(learner.replay.a[768:1024, 3:]).min(axis=1).max() > 0.0
    learner.iteration()
    assert np.abs(learner.act(states)[:, 3:]).max() > 0.0


def test_train_run_resumes_to_the_same_curve(tmp_path):
    # lr_final_fraction 1: a decay follows total_samples, which this test changes on resume.
    config = tiny_pass_config(total_samples=3 * 512, lr_final_fraction=1.0, time_budget_s=600.0)
    straight = train_irrl(config, tmp_path / "straight", progress=False)
    train_irrl(dataclasses.replace(config, total_samples=2 * 512), tmp_path / "resumed", progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        train_irrl(config, tmp_path / "resumed", progress=False)
    with pytest.raises(ValueError, match="other settings \\(critic_lr\\)"):
        train_irrl(dataclasses.replace(config, critic_lr=0.1), tmp_path / "resumed", resume=True, progress=False)
    resumed = train_irrl(config, tmp_path / "resumed", resume=True, progress=False)

    def curve(name):
        with open(tmp_path / name / "curve.csv") as f:
            return [(r["samples"], r["val_re"], r["val_reward"], r["critic_loss"]) for r in csv.DictReader(f)]

    assert straight["samples"] == resumed["samples"] == 3 * 512
    assert curve("resumed") == curve("straight")  # the RNG streams, optimizers and replay all came back
    assert len(curve("straight")) == 4
    for name in ("policy.pt", "curve.png", "config.json", "summary.json"):
        assert (tmp_path / "straight" / name).exists()
    # TensorBoard holds the curve too, the resumed run's two sessions (two event files) as one
    logged = scalars(tmp_path / "resumed" / "tensorboard")
    rows = curve("resumed")
    assert [step for step, _ in logged["validation/Re"]] == [int(r[0]) for r in rows]
    np.testing.assert_allclose([v for _, v in logged["validation/mean_reward"]], [float(r[2]) for r in rows], rtol=1e-6)
    assert {"train/critic_loss", "train/noise_std", "time/wall_time_s"} <= set(logged)
    assert "training states                 1,536" in format_summary(resumed).splitlines()


def test_config_files_are_complete_and_typed():
    for task, setting in [
        ("pass", "fast"),
        ("pass", "paper"),
        ("chip", "fast"),
        ("chip", "paper"),
        ("chip", "scratch"),
    ]:
        config = IRRLConfig.for_task(task, setting)
        assert config.task == task and config.setting == setting
    with pytest.raises(
        ValueError, match=r"no IRRL config irrl_pass_turbo\.toml; the settings of 'pass': fast, paper\.$"
    ):
        IRRLConfig.for_task("pass", "turbo")
    # Chip-v0's default and its scratch setting differ in the start, the mirror fold and the rates' decay alone.
    fast, scratch = (dataclasses.asdict(IRRLConfig.for_task("chip", s)) for s in ("fast", "scratch"))
    differ = {k for k in fast if fast[k] != scratch[k]}
    assert differ == {
        "setting",
        "start_agent",
        "actor_hold_samples",
        "noise_start",
        "warmup_samples",
        "mirror",
        "lr_final_fraction",
    }


def tiny_chip_config(**kw) -> IRRLConfig:
    """Chip-v0's default config (started from the curl kick law) cut down to seconds."""
    base = dict(critic_updates_per_iteration=4, eval_every_samples=512, n_validation_states=200, hidden=[64, 64])
    return IRRLConfig.for_task("chip", **{**base, "start_fit_steps": 400, **kw})


def test_the_actor_starts_from_an_agent_and_is_held_while_the_critic_learns(tmp_path):
    config = tiny_chip_config(actor_hold_samples=768, target_networks=True)
    learner = IRRL(config, TaskProblem("chip"))
    states = learner.problem.sample_states(np.random.default_rng(8), 500)
    curl = CurlAgent(task_spec(learner.problem.task))
    error = lambda: np.abs(learner.act(states) - curl.act(states)).mean()  # noqa: E731 (the target actor acts)
    before = error()
    learner.fit_actor(curl.act)
    assert before > 0.2 and error() < 0.05, (before, error())
    fitted = copy.deepcopy(learner.actor.state_dict())
    critic = copy.deepcopy(learner.critic.state_dict())
    target_critic = copy.deepcopy(learner.target_critic.state_dict())

    def same(a, b, atol=0.0):
        return all(torch.allclose(a[k], b[k], rtol=0.0, atol=atol) for k in a)

    learner.iteration()
    learner.iteration()  # 512 states in the memory: held through both iterations' updates
    # Polyak averaging of equal weights leaves them equal up to rounding.
    assert same(learner.actor.state_dict(), fitted) and same(learner.target_actor.state_dict(), fitted, 1e-6)
    assert not same(learner.critic.state_dict(), critic)
    assert not same(learner.target_critic.state_dict(), target_critic)  # the target critic follows
    learner.iteration()  # 768: the actor follows the critic from here on
    assert not same(learner.actor.state_dict(), fitted)


def test_a_run_records_its_start_agent_and_refuses_a_missing_one(tmp_path):
    summary = train_irrl(tiny_chip_config(total_samples=512), tmp_path / "run", progress=False)
    start = json.loads((tmp_path / "run" / "start_agent.json").read_text())
    assert start["file"] == "curl"  # a kick law of the task, by name: recorded with its module's sha256
    assert start["sha256"] == hashlib.sha256(Path(chip_v0.__file__).read_bytes()).hexdigest()
    curl = evaluate_val(CurlAgent(task_spec(get_task("chip"))).act)
    with open(tmp_path / "run" / "curve.csv") as f:
        first = next(csv.DictReader(f))
    # The first validation point is the fitted actor's: it scores as the curl agent does, not as a random actor.
    assert start["fit_mse"] < 0.01 and curl > 0.05 and float(first["val_re"]) > 0.05
    assert summary["samples"] == 512
    with pytest.raises(ValueError, match=r"'agents/nope\.py': neither a kick law of Chip-v0 \(heuristic, curl\)"):
        train_irrl(tiny_chip_config(start_agent="agents/nope.py"), tmp_path / "nope", progress=False)


def test_a_run_starts_from_an_agent_file_too(tmp_path, monkeypatch):
    """An agent file named by its path relative to the working directory, recorded with the file's sha256."""
    agent = tmp_path / "lob.py"
    agent.write_text("from football_bench.kicks import HeuristicAgent as Agent\n")
    monkeypatch.chdir(tmp_path)
    train_irrl(tiny_chip_config(total_samples=256, start_agent="lob.py"), tmp_path / "run", progress=False)
    start = json.loads((tmp_path / "run" / "start_agent.json").read_text())
    assert start["file"] == "lob.py" and start["sha256"] == hashlib.sha256(agent.read_bytes()).hexdigest()


def evaluate_val(act) -> float:
    return validate(act, TaskProblem("chip"), 200, tiny_chip_config().validation_seed)[0]


@pytest.fixture(scope="module")
def tiny_pass_run(tmp_path_factory):
    """A barely trained IRRL run on Pass-v0 (its actor and critic are what diagnose reads)."""
    run_dir = tmp_path_factory.mktemp("run") / "irrl-pass"
    train_irrl(tiny_pass_config(total_samples=512), run_dir, progress=False)
    return run_dir


def test_diagnose_compares_the_actor_with_both_planners(tiny_pass_run, tmp_path, capsys):
    assert main(["diagnose", str(tiny_pass_run), "--states", "2", "--flights", "8", "--out", str(tmp_path)]) == 0
    assert "planner (reward)" in capsys.readouterr().out
    doc = json.loads((tmp_path / "diagnosis.json").read_text())
    assert (tmp_path / "diagnosis.png").stat().st_size > 10_000
    kicks, line = doc["kicks"], doc["line"]
    assert set(kicks) == {"actor", "planner (success)", "planner (reward)"}
    # Both ends of the line are the kicks themselves, flown on the same parameter draws.
    assert line[0] == {"lambda": 0.0, **kicks["actor"]}
    assert line[-1] == {"lambda": 1.0, **kicks["planner (reward)"]}
    # The planners search the simulator itself; 512 training states leave the actor far behind.
    assert kicks["planner (reward)"]["reward"] > kicks["actor"]["reward"]
    assert kicks["planner (success)"]["success"] > kicks["actor"]["success"]
    assert kicks["actor"]["spin_radps"] == 0.0  # Pass-v0's config holds spin at zero
    assert all(0.0 < k["speed_mps"] <= 34.0 + 1e-9 and 0.0 <= k["elevation_deg"] <= 90.0 for k in kicks.values())
    # Under no action error a kick is itself; the planner's optimum only loses under an error.
    jitter = doc["jitter"]["planner (reward)"]
    assert [r["std"] for r in jitter] == [0.0, 0.0025, 0.005, 0.01, 0.02]
    assert jitter[0] == {"std": 0.0, **kicks["planner (reward)"]}
    assert jitter[-1]["reward"] < jitter[0]["reward"]


def test_diagnose_refuses_what_it_cannot_read(tiny_pass_run, tmp_path, capsys):
    assert main(["diagnose", str(tmp_path)]) == 1
    assert "not a training run directory" in capsys.readouterr().err
    run = tmp_path / "copy"
    shutil.copytree(tiny_pass_run, run)
    (run / "checkpoint.pt").unlink()
    assert main(["diagnose", str(run)]) == 1
    assert "no checkpoint.pt" in capsys.readouterr().err
    config = json.loads((run / "config.json").read_text())
    (run / "config.json").write_text(json.dumps({**config, "algorithm": "ddpg"}))
    assert main(["diagnose", str(run)]) == 1
    assert "a ddpg run" in capsys.readouterr().err
    (run / "config.json").write_text(json.dumps({**config, "gamma": 0.9}))
    assert main(["diagnose", str(run)]) == 1
    assert "unknown IRRL settings ['gamma']" in capsys.readouterr().err


def test_a_mirror_learner_is_one_policy_for_both_sides(tmp_path):
    """With ``mirror`` the networks see dr = 3 states as their dr = 1 mirror images: the replay holds no
    dr = 3 state, the greedy kicks of mirrored states are exactly mirrored, and the saved policy acts so."""
    config = tiny_chip_config(total_samples=512, mirror=True, actor_hold_samples=0, start_fit_steps=50)
    train_irrl(config, tmp_path / "run", progress=False)
    learner = IRRL(config, TaskProblem("chip"))
    learner.load_state_dict(torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)["learner"])
    assert learner.replay.count == 512 and set(np.unique(learner.replay.s[:512, 3])) == {1.0, 2.0}
    states = learner.problem.sample_states(np.random.default_rng(4), 300)
    mirrored = states * [-1, 1, 1, 1, -1, 1, 1]
    mirrored[:, 3] = 4.0 - states[:, 3]
    side = states[:, 3] != 2
    np.testing.assert_array_equal(learner.act(mirrored)[side], mirror_actions(learner.act(states))[side])
    agent = policy_agent(tmp_path / "run" / "policy.pt", task_spec(get_task("chip")))
    np.testing.assert_allclose(agent.act(states), learner.act(states), atol=1e-6)
    with pytest.raises(ValueError, match="Pass-v0 has no mirror fold"):
        IRRL(tiny_pass_config(mirror=True), TaskProblem("pass")).iteration()
