"""Every committed reference agent loads its committed weights offline and follows the contract."""

from __future__ import annotations

import json

import numpy as np
import pytest

import football_bench
from football_bench.constants import AGENTS_DIR, REPO_ROOT
from football_bench.evaluation import AgentError, load_agent, task_spec
from football_bench.evaluation.validate import validate_agent
from football_bench.kicks import KICK_LAWS
from football_bench.tasks import TASKS, action_to_kick, get_task

TRAINED = sorted(p for task in TASKS for p in AGENTS_DIR.glob(f"*_{task}.py"))
"""The trained reference agents, ``<algorithm>_<task>.py``."""


def test_every_algorithm_has_an_agent_per_task():
    names = {p.stem for p in TRAINED}
    assert names == {f"{a}_{t}" for a in ("irrl", "ddpg", "ppo", "td3", "sac") for t in TASKS}


@pytest.mark.parametrize(
    "path",
    [pytest.param(p, marks=() if p.stem.startswith("irrl_") else pytest.mark.slow) for p in TRAINED],
    ids=lambda p: p.stem,
)
def test_trained_agent_follows_the_contract_on_its_task_only(path):
    algorithm, task = path.stem.split("_")
    assert "OK" in validate_agent(path, task, timing_s=0.05)
    agent = load_agent(path, task_spec(get_task(task)))
    assert agent.name == algorithm and agent.agent.training_samples > 0
    other = next(t for t in TASKS if t != task)
    with pytest.raises(AgentError, match=f"trained on '{task}', not '{other}'"):
        load_agent(path, task_spec(get_task(other)))


def test_planner_curls_a_kick_past_the_wall_and_plans_each_state_alone():
    """Two Chip-v0 states that must be passed beside the wall (dr = 1 and 3), where the straight
    heuristic kick is stopped by the wall: the planner's curled kicks score, and a state's kick is
    the same whether it is planned alone or in a batch."""
    task = get_task("chip")
    spec = task_spec(task)
    states = np.array(
        [[14.337, -24.834, 0.0, 1.0, 9.407, -16.293, 1.2], [-17.695, -21.591, 0.0, 3.0, -10.832, -13.218, 1.2]]
    )
    planner = load_agent(AGENTS_DIR / "planner.py", spec).agent
    kicks = planner.act(states)
    np.testing.assert_array_equal(planner.act(states[1:]), kicks[1:])
    heuristic = load_agent(AGENTS_DIR / "heuristic.py", spec).agent.act(states)
    rng = np.random.default_rng(0)
    planned = task.fly(states, kicks, rng, 200)[0].success.mean(axis=1)
    straight = task.fly(states, heuristic, rng, 200)[0].success.mean(axis=1)
    assert np.all(planned > 0.8) and np.all(straight < 0.1), (planned, straight)


def test_curl_agent_curls_side_kicks_back_towards_the_goal_on_chip_only():
    """Beside the wall the curl agent lifts the ball at 26 degrees, aimed off the goal line towards the
    required side, with the full sidespin that turns it back: on a test-like side state (dr = 3, x = -12.5 m)
    it scores where the straight heuristic kick does not; over the wall (dr = 2) it is the heuristic's lob."""
    task = get_task("chip")
    spec = task_spec(task)
    states = np.array(
        [[-12.487, -21.075, 0.0, 3.0, -7.604, -12.834, 1.2], [-12.487, -21.075, 0.0, 2.0, -7.604, -12.834, 1.2]]
    )
    kicks = load_agent(AGENTS_DIR / "curl.py", spec).agent.act(states)
    heuristic = load_agent(AGENTS_DIR / "heuristic.py", spec).agent.act(states)
    np.testing.assert_array_equal(kicks[1], heuristic[1])
    v, w = action_to_kick(kicks[:1].astype(np.float64))
    assert np.degrees(np.arcsin(v[0, 2] / np.linalg.norm(v[0]))) == pytest.approx(26.0, abs=0.01)
    off = np.degrees(np.arctan2(v[0, 1], v[0, 0]) - np.arctan2(21.075, 12.487))
    assert off == pytest.approx(-21.0, abs=0.01)  # dr = 3: aimed to the right of the goal centre (seen from the ball)
    assert w[0, 2] == pytest.approx(62.8, abs=0.01)  # turning left, back towards the goal
    rng = np.random.default_rng(0)
    curled = task.fly(states[:1], kicks[:1], rng, 200)[0].success.mean()
    straight = task.fly(states[:1], heuristic[:1], rng, 200)[0].success.mean()
    assert curled > 0.5 and straight < 0.1, (curled, straight)
    with pytest.raises(AgentError, match="Pass-v0 has no 'curl' kick law; its kick laws: heuristic"):
        load_agent(AGENTS_DIR / "curl.py", task_spec(get_task("pass")))


@pytest.mark.parametrize(
    ("agent", "task"),
    [
        (a, t)
        for t in TASKS
        for a in KICK_LAWS
        if (REPO_ROOT / "leaderboard" / "entries" / t / f"{a}.self.json").is_file()
    ],
)
def test_kick_laws_are_the_agents_of_the_leaderboard_entries(agent, task):
    """``agents/heuristic.py`` and ``agents/curl.py`` are the library's kick laws: evaluated on the public seed
    they reproduce their self-reported entries' metrics exactly."""
    loaded = load_agent(AGENTS_DIR / f"{agent}.py", task_spec(get_task(task)))
    assert isinstance(loaded.agent, KICK_LAWS[agent])
    entry = json.loads((REPO_ROOT / "leaderboard" / "entries" / task / f"{agent}.self.json").read_text())
    metrics = football_bench.evaluate(loaded.agent, task, progress=False).doc["metrics"]
    if "Re_other_aero" not in entry["metrics"]:
        metrics.pop("Re_other_aero")  # an entry made before the cross-model figure
    assert metrics == entry["metrics"]


@pytest.mark.parametrize("task", list(TASKS))
@pytest.mark.parametrize("agent", ["heuristic", "random"])
def test_untrained_reference_agents_follow_the_contract_on_every_task(agent, task):
    assert "OK" in validate_agent(AGENTS_DIR / f"{agent}.py", task, batch=32, timing_s=0.05)


@pytest.mark.parametrize("task", list(TASKS))
def test_planner_plans_every_task_and_beats_the_heuristic(task):
    """The model-based ceiling knows every task: from its heuristic start, its search only gains."""
    t = get_task(task)
    spec = task_spec(t)
    states = t.reliability_states()[:1]
    planned = load_agent(AGENTS_DIR / "planner.py", spec).agent.act(states)
    straight = load_agent(AGENTS_DIR / "heuristic.py", spec).agent.act(states)
    rng = np.random.default_rng(0)
    assert t.fly(states, planned, rng, 200)[0].reward.mean() >= t.fly(states, straight, rng, 200)[0].reward.mean()
