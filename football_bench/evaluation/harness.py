"""Evaluate an agent under SPEC §7: Re, t_a, R_r and R_r@50 from one seed."""

from __future__ import annotations

import dataclasses
import datetime as dt
import importlib.metadata
import os
import platform
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from football_bench import BENCHMARK_VERSION
from football_bench.constants import REPO_ROOT
from football_bench.evaluation.contract import Agent, AgentError, call_act, check_deterministic
from football_bench.evaluation.protocol import (
    N_R50_STATES,
    N_RELIABILITY_FLIGHTS,
    N_TEST,
    PUBLIC,
    Seed,
    reliability_labels,
    reliability_states,
)
from football_bench.evaluation.results import SCHEMA_NAME, SCHEMA_VERSION, seal
from football_bench.evaluation.stats import wilson_interval
from football_bench.physics import Engine
from football_bench.tasks import Task, TaskEvent, get_task

PACKAGES = ("football-bench", "numpy", "numba", "mujoco", "scipy", "gymnasium", "torch", "stable-baselines3")


@dataclass(frozen=True)
class Result:
    """An evaluation: the sealed result document (see ``docs/results-format.md``) and accessors."""

    doc: dict[str, Any]
    details: dict[str, Any] | None = dataclasses.field(default=None, compare=False, repr=False)
    """In memory only: test and reliability states with their full outcomes (for plots)."""

    @property
    def metrics(self) -> dict[str, Any]:
        return self.doc["metrics"]

    @property
    def re(self) -> float:
        return self.metrics["Re"]

    @property
    def task_id(self) -> str:
        return self.doc["task"]["id"]


def _environment() -> dict[str, Any]:
    packages = {}
    for name in PACKAGES:
        try:
            packages[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "packages": packages,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu": cpu,
        "cpu_count": os.cpu_count() or 1,
    }


def _act(agent: Agent, states: np.ndarray, batch: int, where: str, bar: tqdm) -> np.ndarray:
    out = []
    for start in range(0, states.shape[0], batch):
        out.append(call_act(agent, states[start : start + batch], where))
        bar.update(min(batch, states.shape[0] - start))
    return np.concatenate(out)


def evaluate(
    agent: Agent,
    task: Task | str,
    *,
    seed: Seed = PUBLIC,
    engine: Engine | str = "fast",
    agent_name: str | None = None,
    agent_file: str | Path | None = None,
    agent_sha256: str | None = None,
    act_batch: int = 1000,
    progress: bool = True,
    where: str | None = None,
    on_phase: Callable[[str], None] | None = None,
) -> Result:
    """Evaluate ``agent`` (anything with ``act(obs) -> actions``) on ``task`` under SPEC §7.

    The test states, reliability states and every flight's physical parameters come from
    ``seed``; the same agent evaluated twice gives identical metrics and per-state outcomes.
    """
    task = get_task(task) if isinstance(task, str) else task
    sim = task.engine(engine)
    where = where or agent_name or type(agent).__name__
    streams = seed.streams(task)
    start = time.perf_counter()
    if callable(getattr(agent, "reset", None)):
        try:
            agent.reset(int(streams["agent"].integers(2**63)))
        except Exception as exc:
            raise AgentError(f"{where}: `reset(seed)` raised {type(exc).__name__}: {exc}.") from exc
    test_states = task.sample_states(streams["test_states"], N_TEST)
    rel_states = reliability_states(task)
    r50_states = task.sample_states(streams["r50_states"], N_R50_STATES)
    n_states = N_TEST + len(rel_states) + N_R50_STATES
    with tqdm(total=n_states, desc=f"{task.id} agent", unit="state", disable=not progress, file=sys.stderr) as bar:
        test_actions = _act(agent, test_states, act_batch, where, bar)
        rel_actions = _act(agent, rel_states, act_batch, where, bar)
        check_deterministic(agent, rel_states, rel_actions, where)
        r50_actions = _act(agent, r50_states, act_batch, where, bar)
    if on_phase:
        on_phase("flights")
    test, _ = task.fly(test_states, test_actions, streams["test_flights"], engine=sim)
    rel, _ = task.fly(rel_states, rel_actions, streams["reliability_flights"], N_RELIABILITY_FLIGHTS, engine=sim)
    r50, _ = task.fly(r50_states, r50_actions, streams["r50_flights"], N_RELIABILITY_FLIGHTS, engine=sim)
    success, t_s = test.success[:, 0], test.t_s_spm[:, 0]
    n_success = int(success.sum())
    rel_rates = rel.success.mean(axis=1)
    r50_rates = r50.success.mean(axis=1)
    events = test.event_names()[:, 0]
    metrics = {
        "Re": n_success / N_TEST,
        "Re_ci95": list(wilson_interval(n_success, N_TEST)),
        "successes": n_success,
        "t_a": float(t_s.mean()),
        "t_a_success": float(t_s[success].mean()) if n_success else None,
        "mean_reward": float(test.reward.mean()),
        "events": {e.name.lower(): int(np.sum(events == e.name.lower())) for e in TaskEvent},
        "R_r": {
            "labels": reliability_labels(task),
            "rates": rel_rates.tolist(),
            "mean": float(rel_rates.mean()),
            "worst": float(rel_rates.min()),
        },
        "R_r50": {"rates": r50_rates.tolist(), "mean": float(r50_rates.mean()), "worst": float(r50_rates.min())},
    }
    if agent_file is not None:
        path = Path(agent_file).resolve()
        agent_file = str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)
    doc = {
        "schema": SCHEMA_NAME,
        "schema_version": SCHEMA_VERSION,
        "benchmark_version": BENCHMARK_VERSION,
        "task": {"id": task.id, "version": task.version},
        "seed": {
            "kind": seed.kind,
            "value": seed.value if seed.kind == "public" else None,
            "fingerprint": seed.fingerprint,
        },
        "engine": {"name": sim.name, "timestep_s": sim.timestep_s},
        "protocol": {"n_test": N_TEST, "n_reliability_flights": N_RELIABILITY_FLIGHTS, "n_r50_states": N_R50_STATES},
        "agent": {
            "name": agent_name or str(getattr(agent, "name", type(agent).__name__)),
            "category": str(getattr(agent, "category", "unspecified")),
            "training_samples": getattr(agent, "training_samples", None),
            "file": agent_file,
            "sha256": agent_sha256,
        },
        "metrics": metrics,
        "per_state": {
            "test": {
                "success": success.astype(int).tolist(),
                "reward": test.reward[:, 0].tolist(),
                "t_s": t_s.tolist(),
                "event": events.tolist(),
            },
            "reliability": {
                "states": rel_states.tolist(),
                "actions": rel_actions.tolist(),
                "successes": rel.success.sum(axis=1).astype(int).tolist(),
            },
            "r50": {"states": r50_states.tolist(), "successes": r50.success.sum(axis=1).astype(int).tolist()},
        },
        "run": {
            "wall_time_s": time.perf_counter() - start,
            "created_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            **_environment(),
        },
    }
    details = {"test_states": test_states, "test": test, "reliability_states": rel_states, "reliability": rel}
    return Result(seal(doc), details)
