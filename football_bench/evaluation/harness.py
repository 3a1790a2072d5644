"""Evaluate an agent under SPEC §7: Re, t_a, R_r and R_r@50 from one seed."""

from __future__ import annotations

import dataclasses
import datetime as dt
import importlib.metadata
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from football_bench.constants import REPO_ROOT
from football_bench.evaluation.contract import Agent, AgentError, check_actions, check_deterministic, invoke_act
from football_bench.evaluation.protocol import (
    N_R50_STATES,
    N_RELIABILITY_FLIGHTS,
    N_TEST,
    PUBLIC,
    Seed,
)
from football_bench.evaluation.results import SCHEMA_NAME, SCHEMA_VERSION, seal, write_result
from football_bench.evaluation.stats import wilson_interval
from football_bench.physics import AERO_NAMES, DEFAULT_AERO, Engine
from football_bench.tasks import ACTION_DIM, Task, TaskEvent, get_task
from football_bench.version import BENCHMARK_VERSION

ISOLATION_LEVELS = ("sandbox", "process", "none")
"""Where the agent ran: a bubblewrap sandbox, a plain child process, or the evaluator's own process."""
ActBatches = Callable[[list[np.ndarray]], Iterable[object]]
"""Acts on many batches at once, answering in order (an agent fanned out over Ray workers)."""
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

    def save(self, path: str | Path) -> Path:
        """Write the result file (validated, atomically; ``write_result``) to ``path``; returns it."""
        return write_result(self.doc, path)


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


def _act(
    agent: Agent,
    states: np.ndarray,
    batch: int,
    where: str,
    bar: tqdm,
    report: Callable[[int], None],
    act_batches: ActBatches | None,
) -> np.ndarray:
    batches = [states[start : start + batch] for start in range(0, states.shape[0], batch)]
    answers = act_batches(batches) if act_batches else (invoke_act(agent, b, where) for b in batches)
    out = []
    for obs, actions in zip(batches, answers, strict=True):
        out.append(check_actions(actions, obs.shape[0], ACTION_DIM, where))
        bar.update(obs.shape[0])
        report(obs.shape[0])
    return np.concatenate(out)


def metrics_from_outcomes(per_state: dict[str, Any], n_flights: int, labels: list[str]) -> dict[str, Any]:
    """SPEC §7's metrics from the per-state outcomes of a result document: how the harness
    computes them, and how the leaderboard checks a submitted file's figures."""
    success = np.asarray(per_state["test"]["success"], dtype=bool)
    t_s = np.asarray(per_state["test"]["t_s"], dtype=np.float64)
    events = np.asarray(per_state["test"]["event"])
    n, n_success = success.size, int(success.sum())
    rel_rates = np.asarray(per_state["reliability"]["successes"], dtype=np.float64) / n_flights
    r50_rates = np.asarray(per_state["r50"]["successes"], dtype=np.float64) / n_flights
    return {
        "Re": n_success / n,
        "Re_ci95": list(wilson_interval(n_success, n)),
        "successes": n_success,
        "t_a": float(t_s.mean()),
        "t_a_success": float(t_s[success].mean()) if n_success else None,
        "mean_reward": float(np.mean(per_state["test"]["reward"])),
        "events": {e.name.lower(): int(np.sum(events == e.name.lower())) for e in TaskEvent},
        "R_r": {"labels": labels, **rate_summary(rel_rates)},
        "R_r50": rate_summary(r50_rates),
        **_other_aero_metrics(per_state),
    }


def _other_aero_metrics(per_state: dict[str, Any]) -> dict[str, Any]:
    """``Re_other_aero``: Re of the same test actions flown under each other aerodynamic model, with the mean
    and worst of them (absent from results made before the models existed)."""
    other = per_state["test"].get("success_other_aero")
    if not other:
        return {}
    re = {name: float(np.mean(np.asarray(s, dtype=bool))) for name, s in other.items()}
    return {"Re_other_aero": {"models": re, "mean": float(np.mean(list(re.values()))), "worst": min(re.values())}}


def rate_summary(rates: np.ndarray) -> dict[str, Any]:
    """Per-state success rates with their mean and worst."""
    return {"rates": rates.tolist(), "mean": float(rates.mean()), "worst": float(rates.min())}


def evaluate(
    agent: Agent,
    task: Task | str,
    *,
    seed: Seed = PUBLIC,
    engine: Engine | str = "fast",
    aero: str = DEFAULT_AERO,
    agent_name: str | None = None,
    agent_file: str | Path | None = None,
    agent_sha256: str | None = None,
    act_batch: int = 1000,
    progress: bool = True,
    quiet: bool = False,
    where: str | None = None,
    isolation: str = "none",
    on_progress: Callable[[float], None] | None = None,
    act_batches: ActBatches | None = None,
) -> Result:
    """Evaluate ``agent`` (anything with ``act(obs) -> actions``) on ``task`` under SPEC §7.

    The test states, reliability states and every flight's physical parameters come from
    ``seed``; the same agent evaluated twice gives identical metrics and per-state outcomes.
    ``isolation`` records where the agent ran: an object of this process is ``"none"`` (never
    accepted as verified); :func:`football_bench.evaluation.sandbox.evaluate_file` runs agent
    files in their own process. ``quiet`` hides the progress bar (as ``progress=False``, the command
    line's ``--quiet``). ``on_progress`` receives the fraction done (0 to 1). ``act_batches`` acts
    on all the batches of a phase at once (``agent`` fanned out over Ray), each answer checked as
    ``act``'s. On a hidden seed the result holds aggregates only, no per-state outcomes. ``aero`` picks
    the aerodynamic model the agent is scored under (the official results: the default, the paper's); the
    test actions are flown under every other model too, on the same flight parameters (``Re_other_aero``:
    robustness to the ball model).
    """
    if isolation not in ISOLATION_LEVELS:
        raise ValueError(f"isolation must be one of {ISOLATION_LEVELS}, not {isolation!r}.")
    task = get_task(task) if isinstance(task, str) else task
    sim = task.engine(engine, aero)
    where = where or agent_name or type(agent).__name__
    streams = seed.streams(task)
    start = time.perf_counter()
    if callable(getattr(agent, "reset", None)):
        try:
            agent.reset(int(streams["agent"].integers(2**63)))
        except AgentError:
            raise
        except Exception as exc:
            raise AgentError(f"{where}: `reset(seed)` raised {type(exc).__name__}: {exc}.") from exc
    test_states = task.sample_states(streams["test_states"], N_TEST)
    rel_states = task.reliability_states()
    r50_states = task.sample_states(streams["r50_states"], N_R50_STATES)
    n_states = N_TEST + len(rel_states) + N_R50_STATES
    acted = 0

    def report(n: int) -> None:  # acting is most of a slow agent's time; the flights take the last tenth
        nonlocal acted
        acted += n
        if on_progress:
            on_progress(0.9 * acted / n_states)

    with tqdm(
        total=n_states, desc=f"{task.id} agent", unit="state", disable=quiet or not progress, file=sys.stderr
    ) as bar:
        test_actions = _act(agent, test_states, act_batch, where, bar, report, act_batches)
        rel_actions = _act(agent, rel_states, act_batch, where, bar, lambda n: None, act_batches)
        check_deterministic(agent, rel_states, rel_actions, where)
        report(len(rel_states))
        r50_actions = _act(agent, r50_states, act_batch, where, bar, report, act_batches)
    test, _ = task.fly(test_states, test_actions, streams["test_flights"], engine=sim)
    rel, _ = task.fly(rel_states, rel_actions, streams["reliability_flights"], N_RELIABILITY_FLIGHTS, engine=sim)
    r50, _ = task.fly(r50_states, r50_actions, streams["r50_flights"], N_RELIABILITY_FLIGHTS, engine=sim)
    success_other = {
        other: task.fly(
            test_states, test_actions, seed.streams(task)["test_flights"], engine=task.engine(sim.name, other)
        )[0]
        .success[:, 0]
        .astype(int)
        .tolist()
        for other in AERO_NAMES
        if other != sim.aero
    }
    success, t_s = test.success[:, 0], test.t_s_spm[:, 0]
    events = test.event_names()[:, 0]
    per_state = {
        "test": {
            "success": success.astype(int).tolist(),
            "reward": test.reward[:, 0].tolist(),
            "t_s": t_s.tolist(),
            "event": events.tolist(),
            "success_other_aero": success_other,
        },
        "reliability": {
            "states": rel_states.tolist(),
            "actions": rel_actions.tolist(),
            "successes": rel.success.sum(axis=1).astype(int).tolist(),
        },
        "r50": {"states": r50_states.tolist(), "successes": r50.success.sum(axis=1).astype(int).tolist()},
    }
    metrics = metrics_from_outcomes(per_state, N_RELIABILITY_FLIGHTS, list(task.reliability_labels))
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
        "engine": {"name": sim.name, "timestep_s": sim.timestep_s, "aero": sim.aero},
        "protocol": {"n_test": N_TEST, "n_reliability_flights": N_RELIABILITY_FLIGHTS, "n_r50_states": N_R50_STATES},
        "isolation": isolation,
        "agent": {
            "name": agent_name or str(getattr(agent, "name", type(agent).__name__)),
            "category": str(getattr(agent, "category", "unspecified")),
            "training_samples": getattr(agent, "training_samples", None),
            "file": agent_file,
            "sha256": agent_sha256,
        },
        "metrics": metrics,
        "per_state": per_state,
        "run": {
            "wall_time_s": time.perf_counter() - start,
            "created_utc": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            **_environment(),
        },
    }
    if seed.kind == "hidden":
        del doc["per_state"]  # a hidden seed's outcomes state by state are never published
    if on_progress:
        on_progress(1.0)
    details = {"test_states": test_states, "test": test, "reliability_states": rel_states, "reliability": rel}
    return Result(seal(doc), details)
