"""The evaluation harness: the submission contract, SPEC §7's metrics, result files, comparisons."""

from __future__ import annotations

from typing import Any

from football_bench.evaluation.contract import Agent, AgentError, LoadedAgent, TaskSpec, load_agent, task_spec
from football_bench.evaluation.harness import Result, evaluate
from football_bench.evaluation.protocol import PUBLIC, PUBLIC_SEED, Seed, hidden_seed
from football_bench.evaluation.results import ResultFileError, read_result, write_result
from football_bench.evaluation.stats import PairedComparison, paired_comparison, wilson_interval


class CompareError(ValueError):
    """Two results that must not be compared."""


def compare(a: dict[str, Any], b: dict[str, Any]) -> PairedComparison:
    """Paired comparison of two result documents on their shared test states."""
    for key, what in (("benchmark_version", "benchmark versions"), ("task", "tasks"), ("protocol", "protocols")):
        if a[key] != b[key]:
            raise CompareError(f"the results are from different {what} ({a[key]} vs {b[key]}); compare like with like.")
    if a["seed"]["fingerprint"] != b["seed"]["fingerprint"]:
        raise CompareError(
            "the results were evaluated on different seeds, so their test states differ; evaluate both on one seed."
        )
    return paired_comparison(a["per_state"]["test"]["success"], b["per_state"]["test"]["success"])


__all__ = [
    "PUBLIC",
    "PUBLIC_SEED",
    "Agent",
    "AgentError",
    "CompareError",
    "LoadedAgent",
    "PairedComparison",
    "Result",
    "ResultFileError",
    "Seed",
    "TaskSpec",
    "compare",
    "evaluate",
    "hidden_seed",
    "load_agent",
    "paired_comparison",
    "read_result",
    "task_spec",
    "wilson_interval",
    "write_result",
]
