"""Human-readable tables of results, with the paper's figures beside the agent's."""

from __future__ import annotations

from typing import Any

from football_bench.evaluation.stats import PairedComparison
from football_bench.physics import DEFAULT_AERO
from football_bench.tasks import get_task

NO_PAPER = "the paper has no figures for this task"


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def _num(x: float | None, fmt: str = ".4f") -> str:
    return "—" if x is None else format(x, fmt)


def format_result(doc: dict[str, Any]) -> str:
    m = doc["metrics"]
    task = doc["task"]["id"]
    paper = get_task(task).paper or {}
    lo, hi = m["Re_ci95"]
    seed = doc["seed"]
    seed_text = (
        f"public seed {seed['value']}" if seed["kind"] == "public" else f"hidden seed {seed['fingerprint'][:12]}"
    )
    lines = [
        f"{task} — agent {doc['agent']['name']} — {seed_text} — {doc['engine']['name']} engine, "
        f"{doc['engine'].get('aero', DEFAULT_AERO)} aerodynamics "
        f"— agent isolation: {doc.get('isolation', 'unrecorded')} — {doc['run']['wall_time_s']:.2f} s",
        "",
        f"{'metric':<26}{'this agent':>22}" + "".join(f"{name:>11}" for name in paper),
        f"{'Re (1000 test states)':<26}{_pct(m['Re']) + f' [{100 * lo:.1f}, {100 * hi:.1f}]':>22}"
        + "".join(f"{_pct(p['Re']):>11}" for p in paper.values()),
        f"{'R_r mean':<26}{_pct(m['R_r']['mean']):>22}" + "".join(f"{_pct(p['R_r']):>11}" for p in paper.values()),
        f"{'t_a, all flights [s/m]':<26}{_num(m['t_a']):>22}"
        + "".join(f"{_num(p['t_a']):>11}" for p in paper.values()),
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
        + ("Paper columns: the paper's reported figures (SPEC §7)." if paper else f"No paper columns: {NO_PAPER}."),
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
