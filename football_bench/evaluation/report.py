"""Human-readable tables of results, with the paper's figures beside the agent's."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from football_bench.constants import REPO_ROOT
from football_bench.evaluation.results import ResultFileError, read_result
from football_bench.evaluation.stats import PairedComparison
from football_bench.physics import DEFAULT_AERO
from football_bench.tasks import get_task

NO_PAPER = "the paper has no figures for this task"
CEILING_RESULTS = REPO_ROOT / "leaderboard" / "entries" / "{task}" / "planner.self.json"
"""The benchmark's own ceiling on a task: the model-based planner's self-reported leaderboard entry
(public seed, ``agents/planner.py``)."""
CEILING = "planner"
"""The ceiling's column in the tables."""


def ceiling_metrics(task_name: str) -> dict[str, Any] | None:
    """The metrics of the ceiling's entry on ``task_name``; None where it has none (a new task, or an
    installed package without the repository's leaderboard)."""
    try:
        return read_result(Path(str(CEILING_RESULTS).format(task=task_name)))["metrics"]
    except ResultFileError:
        return None


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def _num(x: float | None, fmt: str = ".4f") -> str:
    return "—" if x is None else format(x, fmt)


def _paper_figures(metrics: dict[str, Any]) -> dict[str, float | None]:
    """A result's metrics as the figures the paper reports (``Task.paper``'s keys)."""
    return {"Re": metrics["Re"], "R_r": metrics["R_r"]["mean"], "t_a": metrics["t_a"]}


def format_result(doc: dict[str, Any]) -> str:
    m = doc["metrics"]
    task = get_task(doc["task"]["id"])
    ceiling = ceiling_metrics(task.name)
    columns = {**({CEILING: _paper_figures(ceiling)} if ceiling else {}), **(task.paper or {})}
    lo, hi = m["Re_ci95"]
    seed = doc["seed"]
    seed_text = (
        f"public seed {seed['value']}" if seed["kind"] == "public" else f"hidden seed {seed['fingerprint'][:12]}"
    )
    lines = [
        f"{task.id} — agent {doc['agent']['name']} — {seed_text} — {doc['engine']['name']} engine, "
        f"{doc['engine'].get('aero', DEFAULT_AERO)} aerodynamics "
        f"— agent isolation: {doc.get('isolation', 'unrecorded')} — {doc['run']['wall_time_s']:.2f} s",
        "",
        f"{'metric':<26}{'this agent':>22}" + "".join(f"{name:>11}" for name in columns),
        f"{'Re (1000 test states)':<26}{_pct(m['Re']) + f' [{100 * lo:.1f}, {100 * hi:.1f}]':>22}"
        + "".join(f"{_pct(p['Re']):>11}" for p in columns.values()),
        f"{'R_r mean':<26}{_pct(m['R_r']['mean']):>22}" + "".join(f"{_pct(p['R_r']):>11}" for p in columns.values()),
        f"{'t_a, all flights [s/m]':<26}{_num(m['t_a']):>22}"
        + "".join(f"{_num(p['t_a']):>11}" for p in columns.values()),
        f"{'t_a, successes [s/m]':<26}{_num(m['t_a_success']):>22}",
        f"{'mean reward':<26}{m['mean_reward']:>22.4f}",
        f"{'R_r worst state':<26}{_pct(m['R_r']['worst']):>22}",
        f"{'R_r@50 mean / worst':<26}{_pct(m['R_r50']['mean']) + ' / ' + _pct(m['R_r50']['worst']):>22}",
        *_other_aero_lines(m),
        "",
        "reliability states (200 flights each): "
        + ", ".join(f"{label} {_pct(r)}" for label, r in zip(m["R_r"]["labels"], m["R_r"]["rates"], strict=True)),
        "test events: " + ", ".join(f"{k} {v}" for k, v in m["events"].items() if v),
        "Re interval: Wilson 95 %. "
        + (
            f"Column {CEILING}: the benchmark's own ceiling, the model-based planner's leaderboard entry "
            "(agents/planner.py, public seed). "
            if ceiling
            else "No ceiling column: this task has no planner entry in the leaderboard. "
        )
        + (
            "Paper columns: the paper's reported figures (SPEC §7)." if task.paper else f"No paper columns: {NO_PAPER}."
        ),
    ]
    return "\n".join(lines)


def _other_aero_lines(m: dict[str, Any]) -> list[str]:
    """The row "Re under the other models" (mean / worst) and each model's Re, where the result has them."""
    other = m.get("Re_other_aero")
    if other is None:
        return []
    models = ", ".join(f"{name} {_pct(re)}" for name, re in other["models"].items())
    mean_worst = _pct(other["mean"]) + " / " + _pct(other["worst"])
    return [f"{'Re, other models mean / worst':<26}{mean_worst:>22}  ({models})"]


def format_comparison(a: dict[str, Any], b: dict[str, Any], cmp: PairedComparison) -> str:
    lo, hi = cmp.ci95
    return "\n".join(
        [
            f"{a['task']['id']}: {a['agent']['name']} (A) vs {b['agent']['name']} (B) on the same {cmp.n} test states",
            f"Re(A) = {_pct(a['metrics']['Re'])}, Re(B) = {_pct(b['metrics']['Re'])}",
            f"difference A - B = {100 * cmp.difference:+.1f} points, 95 % interval [{100 * lo:+.1f}, {100 * hi:+.1f}] "
            "(Newcombe, paired)",
            f"both succeed {cmp.both}, only A {cmp.only_a}, only B {cmp.only_b}, neither {cmp.neither}",
            f"exact McNemar test: p = {cmp.mcnemar_p:.3g}",
        ]
    )
