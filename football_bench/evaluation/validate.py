"""``football-bench validate``: the contract checked in seconds, one clear message per failure."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from football_bench.evaluation.contract import call_act, check_deterministic, task_spec
from football_bench.evaluation.sandbox import AgentProcess, Limits
from football_bench.tasks import get_task

VALIDATION_SEED = 1
"""States for validation come from their own seed, never the evaluation's."""


def validate_agent(
    path: str | Path,
    task_name: str,
    batch: int = 256,
    timing_s: float = 0.5,
    limits: Limits | None = None,
    isolation: str = "auto",
    where: str | None = None,
) -> str:
    """Load, construct and exercise the agent in its own process (as ``evaluate`` will); return a
    summary or raise ``AgentError``. ``where`` names the agent in messages (default: ``path``)."""
    task = get_task(task_name)
    where = where or str(path)
    with AgentProcess(path, task_spec(task), limits=limits, isolation=isolation, where=where) as agent:
        obs = task.sample_states(np.random.default_rng(VALIDATION_SEED), batch)
        first = call_act(agent, obs, where)
        check_deterministic(agent, obs, first, where)
        single = call_act(agent, obs[:1], where)
        notes = []
        if not np.allclose(single, first[:1], atol=1e-5):
            notes.append("note: the first row's action differs between a batch of 1 and a batch of 256")
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < timing_s:
            call_act(agent, obs, where)
            calls += 1
        rate = calls * batch / (time.perf_counter() - start)
        head = f"OK: {where} ({agent.name}) follows the contract for {task.id}: {rate:,.0f} states/s"
        return "\n".join([f"{head} (isolation: {agent.isolation})", *notes])
