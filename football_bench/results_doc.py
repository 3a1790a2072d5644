"""The tables of ``docs/results.md``, generated from the result files they report.

Each table sits between ``<!-- table:NAME:begin -->`` and ``<!-- table:NAME:end -->``;
``python -m football_bench.results_doc`` rewrites them (``--check``: exit 1 when one is stale). The
sources: the leaderboard's entries (public seed: the self-reported entries; hidden seed: the verified
entries' aggregate ``metrics``, nothing else, so a re-verification needs only a rerun of this command)
and the full reproduction's runs over training seeds (``results/reproduce-full/runs``).
"""

from __future__ import annotations

import argparse
import functools
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from football_bench.constants import REPO_ROOT
from football_bench.evaluation.protocol import N_TEST, PUBLIC
from football_bench.over_seeds import iqm
from football_bench.physics import AERO_NAMES, DEFAULT_AERO
from football_bench.reproduce import BUDGETS, Run, RunRecord
from football_bench.tasks import TASKS, get_task

DOC = REPO_ROOT / "docs" / "results.md"
ENTRIES = REPO_ROOT / "leaderboard" / "entries"
RUNS = REPO_ROOT / "results" / "reproduce-full" / "runs"
BLOCK = re.compile(r"<!-- table:(?P<name>[\w-]+):begin -->\n.*?<!-- table:(?P=name):end -->", re.S)

AGENTS: list[tuple[str, str, str | None]] = [
    ("random", "random (`agents/random.py`)", None),
    ("heuristic", "heuristic (`agents/heuristic.py`, vacuum ballistics)", None),
    ("curl", "curl (`agents/curl.py`, hand-made curled lobs; IRRL's start)", None),
    ("irrl", "**IRRL** (`agents/irrl_{task}.py`)", "irrl"),
    ("ddpg", "DDPG (SB3, `agents/ddpg_{task}.py`)", "ddpg"),
    ("td3", "TD3 (SB3, `agents/td3_{task}.py`)", "td3"),
    ("sac", "SAC (SB3, `agents/sac_{task}.py`)", "sac"),
    ("ppo", "PPO (SB3, `agents/ppo_{task}.py`)", "ppo"),
    ("planner", "model-based ceiling (`agents/planner.py`)", None),
    ("planner-reward", "model-based reward ceiling (`agents/planner_reward.py`)", None),
]
"""Headline rows: leaderboard entry name, label, and the reproduced algorithm behind the agent (its runs
over training seeds)."""
VARIANTS: list[tuple[str, str]] = [
    ("irrl", "IRRL as configured (K = 3, no target networks)"),
    ("irrl-k1", "K = 1: no averaging of flights"),
    ("irrl-target", "with target networks (τ = 0.01)"),
    ("irrl-scratch", "from the random initialization: no start agent, no hold, no mirror fold, constant rates"),
]
"""Ablation rows: reproduced variant and what it changes."""
BREAKDOWN_ROWS: list[tuple[str, str, str]] = [
    ("entry", "irrl", "IRRL (reference agent)"),
    ("run", "irrl-scratch", "IRRL from scratch (seed 0)"),
    ("entry", "planner", "model-based ceiling"),
    ("entry", "planner-reward", "model-based reward ceiling"),
    ("entry", "curl", "curl (IRRL's start)"),
]
"""Rows of a task's state-breakdown table (``Task.breakdown``): the task's self-reported entry of an agent, or
seed 0 of an algorithm's reproduction run; rows without a result are left out."""


def _json(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def _re(m: dict[str, Any]) -> str:
    lo, hi = m["Re_ci95"]
    return f"{_pct(m['Re'])} % [{_pct(lo)}, {_pct(hi)}]"


def _seeds(task: str, algorithm: str) -> list[RunRecord]:
    """The full reproduction's finished runs of ``algorithm`` on ``task``, by seed."""
    runs = [Run(algorithm, task, s) for s in BUDGETS["full"].seeds]
    return [RunRecord.load(r, RUNS / r.name) for r in runs if (RUNS / r.name / "result.json").is_file()]


SEEDS = " / ".join(map(str, BUDGETS["full"].seeds))
"""The full reproduction's training seeds, as the tables' headers name them."""


def _over_seeds(records: list[RunRecord]) -> str:
    re = np.array([r.result["metrics"]["Re"] for r in records])
    return f"{_pct(iqm(re))} % ({' / '.join(_pct(x) for x in re)})"


def headline(task: str) -> str:
    """One row per agent: public-seed metrics, the hidden-seed Re, Re over training seeds; the paper's."""
    lines = [
        "| agent | training states | Re [Wilson 95 %] | Re, hidden seed | Re over training seeds: IQM"
        f" (seeds {SEEDS}; intervals: § Reproduction) | R_r mean (per state) | R_r worst | R_r@50 mean / worst"
        " | t_a all / successes [s/m]"
        " | mean reward |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, label, algorithm in AGENTS:
        entry = _json(ENTRIES / task / f"{name}.self.json")
        if entry is None:
            continue
        m, verified = entry["metrics"], _json(ENTRIES / task / f"{name}.verified.json")
        records = _seeds(task, algorithm) if algorithm else []
        samples = entry["agent"]["training_samples"]
        t_success = "—" if m["t_a_success"] is None else f"{m['t_a_success']:.4f}"
        cells = [
            label.format(task=task),
            "—" if samples is None else f"{samples:,}",
            _re(m),
            _re(verified["metrics"]) if verified else "—",
            _over_seeds(records) if records else "—",
            f"{_pct(m['R_r']['mean'])} % ({' / '.join(_pct(r) for r in m['R_r']['rates'])})",
            f"{_pct(m['R_r']['worst'])} %",
            f"{_pct(m['R_r50']['mean'])} / {_pct(m['R_r50']['worst'])} %",
            f"{m['t_a']:.4f} / {t_success}",
            f"{m['mean_reward']:.3f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    for algorithm, paper in (get_task(task).paper or {}).items():
        rr = "—" if paper["R_r"] is None else f"{100 * paper['R_r']:.2f} %"
        ta = "—" if paper["t_a"] is None else f"{paper['t_a']:.4f}"
        cells = [f"paper: {algorithm}", "300,000", f"{_pct(paper['Re'])} %", "", "", rr, "", "", ta, ""]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def ablations() -> str:
    """IRRL's variants over the reproduction's training seeds, against IRRL as configured."""
    lines = [
        f"| task | variant | Re seeds {SEEDS} | Re IQM (intervals: § Reproduction) | against IRRL, per seed [points] "
        "| R_r mean / worst | t_a [s/m] | training wall time |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for task in TASKS:
        base = {r.run.seed: r.result["metrics"]["Re"] for r in _seeds(task, "irrl")}
        for algorithm, label in VARIANTS:
            records = _seeds(task, algorithm)
            if not records:
                continue
            m = [r.result["metrics"] for r in records]
            delta = " / ".join(f"{100 * (x['Re'] - base[r.run.seed]):+.1f}" for r, x in zip(records, m, strict=True))
            cells = [
                get_task(task).id,
                label,
                " / ".join(f"{_pct(x['Re'])}" for x in m) + " %",
                f"{_pct(iqm(np.array([x['Re'] for x in m])))} %",
                "—" if algorithm == "irrl" else delta,
                f"{_pct(np.mean([x['R_r']['mean'] for x in m]))} / {_pct(np.mean([x['R_r']['worst'] for x in m]))} %",
                f"{np.mean([x['t_a'] for x in m]):.4f}",
                f"{np.mean([r.summary['wall_time_s'] for r in records]):.0f} s",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def breakdown(task: str) -> str:
    """The task's test states broken down by its figure (``Task.breakdown``), in bins: test states per bin
    and each agent's success rate there."""
    t = get_task(task)
    states = t.sample_states(PUBLIC.streams(t)["test_states"], N_TEST)
    split = t.breakdown(states)
    kept = ~np.isnan(split.values)
    bins = np.digitize(split.values[kept], split.edges[1:-1])
    n_bins = len(split.edges) - 1
    lines = [
        f"| {split.label} | " + " | ".join(f"{b:.0f}" for b in split.edges[:-1]) + " |",
        "|---|" + "---|" * n_bins,
        "| test states | " + " | ".join(str(int(np.sum(bins == i))) for i in range(n_bins)) + " |",
    ]
    for kind, name, label in BREAKDOWN_ROWS:
        path = (
            ENTRIES / task / f"{name}.self.json" if kind == "entry" else RUNS / Run(name, task, 0).name / "result.json"
        )
        doc = _json(path)
        if doc is None:
            continue
        success = np.asarray(doc["per_state"]["test"]["success"], dtype=float)[kept]
        rates = [success[bins == i].mean() for i in range(n_bins)]
        lines.append(f"| {label} | " + " | ".join(f"{r:.2f}" for r in rates) + " |")
    return "\n".join(lines)


AERO_AGENTS: list[tuple[str, str]] = [
    ("irrl", "IRRL (`agents/irrl_{task}.py`)"),
    ("td3", "TD3 (`agents/td3_{task}.py`)"),
    ("planner", "model-based ceiling (`agents/planner.py`)"),
]
"""Rows of the cross-model table: the agent's self-reported leaderboard entry
(``leaderboard/entries/<task>/<name>.self.json``) and its label."""


def aero() -> str:
    """Each agent's test actions flown under every aerodynamic model (one public-seed evaluation each): Re under
    the official model, under each other one with the drop from the official, and their mean and worst."""
    others = [name for name in AERO_NAMES if name != DEFAULT_AERO]
    lines = [
        f"| task | agent | Re, {DEFAULT_AERO} (official) [Wilson 95 %] | "
        + " | ".join(f"Re, {name} (change) [points]" for name in others)
        + " | other models: mean / worst |",
        "|---|---|---|" + "---|" * len(others) + "---|",
    ]
    for task in TASKS:
        for name, label in AERO_AGENTS:
            doc = _json(ENTRIES / task / f"{name}.self.json")
            if doc is None or "Re_other_aero" not in doc["metrics"]:
                continue
            m = doc["metrics"]
            other = m["Re_other_aero"]
            cells = [
                get_task(task).id,
                label.format(task=task),
                _re(m),
                *(f"{_pct(other['models'][o])} % ({100 * (other['models'][o] - m['Re']):+.1f})" for o in others),
                f"{_pct(other['mean'])} / {_pct(other['worst'])} %",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def tables() -> dict[str, Callable[[], str]]:
    """The generated tables by block name: each task's headline (``headline-<task>``) and, where the task has
    one, its state breakdown (``breakdown-<task>``); the ablations of every task; the cross-model table."""
    found: dict[str, Callable[[], str]] = {}
    for name, task in TASKS.items():
        found[f"headline-{name}"] = functools.partial(headline, name)
        if task.breakdown(task.reliability_states()) is not None:
            found[f"breakdown-{name}"] = functools.partial(breakdown, name)
    found["ablations"] = ablations
    found["aero"] = aero
    return found


def render(text: str) -> str:
    """``text`` with every table block regenerated; an unknown block name is an error."""

    known = tables()

    def block(match: re.Match[str]) -> str:
        name = match["name"]
        if name not in known:
            raise ValueError(f"{DOC.name}: unknown table block {name!r}; known: {', '.join(known)}.")
        return f"<!-- table:{name}:begin -->\n{known[name]()}\n<!-- table:{name}:end -->"

    return BLOCK.sub(block, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m football_bench.results_doc", description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table is stale")
    args = parser.parse_args(argv)
    old = DOC.read_text()
    new = render(old)
    if args.check:
        if new != old:
            print(f"{DOC}: generated tables are stale; run python -m football_bench.results_doc", file=sys.stderr)
            return 1
        return 0
    DOC.write_text(new)
    print(f"{DOC}: {len(BLOCK.findall(new))} tables written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
