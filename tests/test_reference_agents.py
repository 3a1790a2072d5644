"""Every committed reference agent loads its committed weights offline and follows the contract."""

from __future__ import annotations

import numpy as np
import pytest

from football_bench.constants import AGENTS_DIR
from football_bench.evaluation import AgentError, load_agent, task_spec
from football_bench.evaluation.validate import validate_agent
from football_bench.tasks import get_task

TRAINED = sorted(p for task in ("pass", "chip") for p in AGENTS_DIR.glob(f"*_{task}.py"))
"""The trained reference agents, ``<algorithm>_<task>.py``."""


def test_every_algorithm_has_an_agent_per_task():
    names = {p.stem for p in TRAINED}
    assert names == {f"{a}_{t}" for a in ("irrl", "ddpg", "ppo", "td3", "sac") for t in ("pass", "chip")}


@pytest.mark.parametrize("path", TRAINED, ids=lambda p: p.stem)
def test_trained_agent_follows_the_contract_on_its_task_only(path):
    algorithm, task = path.stem.split("_")
    assert "OK" in validate_agent(path, task, timing_s=0.05)
    agent = load_agent(path, task_spec(get_task(task)))
    assert agent.name == algorithm and agent.agent.training_samples > 0
    other = "chip" if task == "pass" else "pass"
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
