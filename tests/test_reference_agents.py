"""Every committed reference agent loads its committed weights offline and follows the contract."""

from __future__ import annotations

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
