"""``football-bench reproduce``: the paper's comparison regenerated over training seeds.

Trains IRRL, its K = 1 ablation and every SB3 baseline on every task over several seeds, each
run a ``football-bench train`` child process (its CPU time and peak memory measured by the OS),
evaluates every trained policy through the submission contract on the public seed, and
writes a report: per-task tables (statistics over training seeds, never over evaluation
episodes), learning curves with a band over seeds, and the model-based ceiling.

Nothing is lost: finished runs are skipped, interrupted ones resume from their checkpoint,
and the report covers whatever has finished, naming what has not.
"""

from __future__ import annotations

import csv
import fcntl
import json
import os
import socket
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from football_bench import over_seeds
from football_bench.algorithms import BASELINES, REPRODUCED
from football_bench.algorithms.config import irrl_config_path, irrl_settings
from football_bench.algorithms.run_agent import agent_file
from football_bench.cluster import check_backend, connected, run_child, storage_path, thread_env
from football_bench.constants import REPO_ROOT as REPO
from football_bench.evaluation import PUBLIC, evaluate_file, read_result, write_result
from football_bench.evaluation.report import NO_PAPER, ceiling_metrics
from football_bench.tasks import TASKS, get_task

ALGORITHMS = REPRODUCED
BEGIN, END = "<!-- reproduce:begin -->", "<!-- reproduce:end -->"
PAPER_TABLE5 = {"irrl": (2359, 4682), "ddpg": (3342, 6243), "ppo": (2408, 5455)}
"""Table 5: computing time of 300k steps [s] and network weights [KB]."""


@dataclass(frozen=True)
class Budget:
    """How much each run of a ``reproduce`` gets."""

    name: str
    total_samples: int
    time_budget_s: float
    eval_every_samples: int
    n_validation_states: int
    hidden: tuple[int, ...] | None = None
    """Hidden widths of every network; None: each config's (512-384)."""
    seeds: tuple[int, ...] = (0, 1, 2)


BUDGETS = {
    "smoke": Budget("smoke", 3_072, 60.0, 1_024, 200, hidden=(64, 64), seeds=(0, 1)),
    "full": Budget("full", 300_000, 900.0, 10_000, 1_000),
}
"""smoke: minutes for all the runs with small networks over two seeds (the fewest that statistics over
seeds take), to show the machinery works (its figures are not results). full: the paper's budget of 300k
training states per run (Table 5), with the 15-minute training budget of the IRRL issue."""


VARIANT_FLAGS = {"": [], "scratch": ["--setting", "scratch"], "k1": ["--k", "1"], "target": ["--target-networks"]}
"""``train`` flags of each variant of a reproduced algorithm (``irrl-k1``: ``irrl`` with ``--k 1``)."""
VARIANT_SETTINGS = {"scratch": "scratch"}
"""The IRRL config setting each variant trains with, where not ``fast``."""


def trains_on(algorithm: str, task: str) -> bool:
    """Whether ``reproduce`` trains ``algorithm`` on ``task``: a baseline on every task, IRRL and its variants
    where the task has the IRRL config they start from (``irrl-scratch``: ``irrl_<task>_scratch.toml``)."""
    base, _, variant = algorithm.partition("-")
    return base != "irrl" or VARIANT_SETTINGS.get(variant, "fast") in irrl_settings(task)


@dataclass(frozen=True)
class Run:
    algorithm: str
    task: str
    seed: int

    @property
    def name(self) -> str:
        return f"{self.algorithm}-{self.task}-seed{self.seed}"

    def command(self, budget: Budget, run_dir: Path, resume: bool) -> list[str]:
        algorithm, _, variant = self.algorithm.partition("-")
        cmd = [sys.executable, "-m", "football_bench.cli", "train", algorithm, "--task", self.task]
        cmd += ["--seed", str(self.seed), "--out", str(run_dir), "--quiet"]
        cmd += ["--total-samples", str(budget.total_samples), "--time-budget", str(budget.time_budget_s)]
        cmd += ["--eval-every", str(budget.eval_every_samples), "--validation-states", str(budget.n_validation_states)]
        if budget.hidden:
            cmd += ["--hidden", *map(str, budget.hidden)]
        return cmd + VARIANT_FLAGS[variant] + (["--resume"] if resume else [])


def plan(budget: Budget, algorithms: tuple[str, ...], tasks: tuple[str, ...]) -> list[Run]:
    """Seed-major order: the first seed of everything finishes first."""
    return [Run(a, t, s) for s in budget.seeds for t in tasks for a in algorithms if trains_on(a, t)]


def _trained(run_dir: Path) -> bool:
    return (run_dir / "summary.json").is_file() and (run_dir / "resources.json").is_file()


def _finished(run_dir: Path) -> bool:
    return _trained(run_dir) and (run_dir / "result.json").is_file()


def _add_resources(run_dir: Path, rusage: Any, wall_s: float) -> None:
    """Accumulate the child's CPU time and peak memory over the sessions of a (resumed) run."""
    path = run_dir / "resources.json"
    old = json.loads(path.read_text()) if path.is_file() else {"cpu_time_s": 0.0, "peak_rss_mib": 0.0, "sessions": 0}
    old = {**old, "cpu_time_s": old["cpu_time_s"] or 0.0, "peak_rss_mib": old["peak_rss_mib"] or 0.0}
    new = {
        "cpu_time_s": round(old["cpu_time_s"] + rusage.ru_utime + rusage.ru_stime, 2),
        "peak_rss_mib": round(max(old["peak_rss_mib"], rusage.ru_maxrss / 1024), 1),
        "sessions": old["sessions"] + 1,
        "last_session_wall_s": round(wall_s, 2),
    }
    tmp = run_dir / ".resources.json.tmp"
    tmp.write_text(json.dumps(new, indent=1) + "\n")
    tmp.replace(path)


def _log(message: str) -> None:
    print(f"[reproduce {time.strftime('%H:%M:%S')}] {message}", flush=True)


def _evaluated(run: Run, run_dir: Path, failed: list[str]) -> dict[str, Any] | None:
    """Score the run's ``policy.pt`` on the public seed into ``result.json``; a failure is logged and listed."""
    try:
        task = get_task(run.task)
        policy = run_dir / "policy.pt"
        with agent_file(policy) as path:
            result = evaluate_file(path, task, seed=PUBLIC, where=str(policy), source=policy)
        write_result(result.doc, run_dir / "result.json")
        return result.doc
    except Exception as exc:
        failed.append(run.name)
        _log(f"{run.name}: evaluation FAILED: {exc}")
        return None


def _finished_line(run: Run, run_dir: Path) -> str:
    summary = json.loads((run_dir / "summary.json").read_text())
    re = read_result(run_dir / "result.json")["metrics"]["Re"]
    return f"{run.name}: {summary['samples']:,} states in {summary['wall_time_s']:.0f} s, test Re {100 * re:.1f} %"


class Progress:
    """The progress lines of an ``execute``: runs done, running and queued, and the time left."""

    def __init__(self, todo: int) -> None:
        self.todo, self.done, self.running, self.start = todo, 0, set[str](), time.perf_counter()

    def started(self, run: Run, run_dir: Path, resume: bool, where: str = "") -> None:
        self.running.add(run.name)
        _log(f"{run.name}: {'resumed' if resume else 'started'}{where} (log: {run_dir / 'train.log'})")

    def finished(self, run: Run, message: str) -> None:
        self.done += 1
        self.running.discard(run.name)
        eta = (time.perf_counter() - self.start) / self.done * (self.todo - self.done)
        queued = self.todo - self.done - len(self.running)
        _log(
            f"[{self.done}/{self.todo}] {message}; running {len(self.running)}, queued {queued}; ETA {eta / 60:.0f} min"
        )


def _train_failed(run: Run, run_dir: Path, rc: int) -> str | None:
    if rc == 0 and (run_dir / "summary.json").is_file():
        return None
    return f"{run.name}: training FAILED (exit {rc}); see {run_dir / 'train.log'}"


def execute(
    runs: list[Run], budget: Budget, out: Path, jobs: int, backend: str = "local", address: str | None = None
) -> list[str]:
    """Train and evaluate every unfinished run, ``jobs`` at a time here or one per Ray task on the cluster
    (``backend``); returns the failed runs' names."""
    failed: list[str] = []
    for run in runs:  # trained before an interruption, not yet evaluated
        if _trained(out / "runs" / run.name) and not _finished(out / "runs" / run.name):
            _evaluated(run, out / "runs" / run.name, failed)
    todo = [r for r in runs if not _trained(out / "runs" / r.name)]
    at_once = f"{jobs} at a time" if backend == "local" else "one Ray task each"
    _log(f"{len(runs) - len(todo)} of {len(runs)} runs already trained; {len(todo)} to go, {at_once}")
    if backend == "ray":
        return failed + _execute_ray(todo, budget, out, address)
    env = thread_env((os.cpu_count() or 1) // jobs)
    running: dict[int, tuple[Run, subprocess.Popen, float]] = {}  # the Popen kept: collected, it reaps its child
    progress = Progress(len(todo))
    pending = list(todo)
    while pending or running:
        while pending and len(running) < jobs:
            run = pending.pop(0)
            run_dir = out / "runs" / run.name
            resume = (run_dir / "checkpoint.pt").is_file()
            run_dir.mkdir(parents=True, exist_ok=True)
            with open(run_dir / "train.log", "a") as log:
                proc = subprocess.Popen(run.command(budget, run_dir, resume), stdout=log, stderr=log, env=env, cwd=REPO)
            running[proc.pid] = (run, proc, time.perf_counter())
            progress.started(run, run_dir, resume)
        pid, status, rusage = os.wait4(-1, 0)
        if pid not in running:
            continue
        run, _, began = running.pop(pid)
        run_dir = out / "runs" / run.name
        _add_resources(run_dir, rusage, time.perf_counter() - began)
        problem = _train_failed(run, run_dir, os.waitstatus_to_exitcode(status))
        if problem is None and _evaluated(run, run_dir, failed) is not None:
            progress.finished(run, _finished_line(run, run_dir))
        else:
            progress.finished(run, problem or f"{run.name}: evaluation FAILED")
            failed += [] if problem is None else [run.name]
    return failed


# ---------------------------------------------------------------- Ray

RAY_RETRIES = 2
"""Retries of a run whose Ray worker died (or whose training failed) before it counts as failed."""


class TrainingFailed(RuntimeError):
    """A run's ``train`` exited without a summary: Ray retries the task, which resumes from the checkpoint."""


def _gpus(run: Run) -> int:
    """GPUs a run's Ray task asks for: one where its IRRL config trains on a CUDA device."""
    base, _, variant = run.algorithm.partition("-")
    if base != "irrl":
        return 0
    config = tomllib.loads(irrl_config_path(run.task, VARIANT_SETTINGS.get(variant, "fast")).read_text())
    return int(str(config.get("device", "cpu")).startswith("cuda"))


def _ray_run(run: Run, budget: Budget, run_dir: Path, board: Any) -> tuple[bool, str]:
    """One run as a Ray task: train (resuming from the checkpoint a lost attempt left) and evaluate, in the
    shared storage; returns whether it finished and its progress line."""
    resume = (run_dir / "checkpoint.pt").is_file()
    run_dir.mkdir(parents=True, exist_ok=True)
    board.put((run.name, resume, socket.gethostname()))
    began = time.perf_counter()
    rc, rusage = run_child(
        run.command(budget, run_dir, resume), log_path=run_dir / "train.log", env=thread_env(1), cwd=str(REPO)
    )
    _add_resources(run_dir, rusage, time.perf_counter() - began)
    problem = _train_failed(run, run_dir, rc)
    if problem is not None:
        raise TrainingFailed(problem)
    failed: list[str] = []
    if _evaluated(run, run_dir, failed) is None:
        return (
            False,
            f"{run.name}: evaluation FAILED; see its Ray worker's log (/tmp/ray/session_latest/logs/ on its node)",
        )
    return True, _finished_line(run, run_dir)


def _execute_ray(todo: list[Run], budget: Budget, out: Path, address: str | None) -> list[str]:
    """Every run a Ray task with one CPU (and a GPU where its config trains on one); a task whose worker
    was lost or whose training failed is retried and resumes from the run's last checkpoint."""
    with connected(address) as ray:
        from ray.util.queue import Queue

        board = Queue()  # the tasks say here when they start, and where
        task = ray.remote(_ray_run)
        retried = {"num_cpus": 1, "max_retries": RAY_RETRIES, "retry_exceptions": [TrainingFailed]}
        refs = {
            task.options(**retried, num_gpus=_gpus(r)).remote(r, budget, out / "runs" / r.name, board): r for r in todo
        }
        progress, failed, by_name = Progress(len(todo)), [], {r.name: r for r in todo}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=1.0)
            while not board.empty():
                name, resume, host = board.get()
                progress.started(by_name[name], out / "runs" / name, resume, f" on {host}")
            for ref in ready:
                run = refs.pop(ref)
                try:
                    ok, message = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    ok, message = (
                        False,
                        f"{run.name}: FAILED after {RAY_RETRIES + 1} attempts: {str(exc).splitlines()[0]}",
                    )
                progress.finished(run, message)
                failed += [] if ok else [run.name]
    return failed


# ---------------------------------------------------------------- report


def _curve(run_dir: Path) -> list[dict[str, float]]:
    with open(run_dir / "curve.csv") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


@dataclass
class RunRecord:
    """One finished run, as the report needs it."""

    run: Run
    result: dict[str, Any]
    summary: dict[str, Any]
    resources: dict[str, Any]
    curve: list[dict[str, float]]

    @classmethod
    def load(cls, run: Run, run_dir: Path) -> RunRecord:
        return cls(
            run,
            read_result(run_dir / "result.json"),
            json.loads((run_dir / "summary.json").read_text()),
            json.loads((run_dir / "resources.json").read_text()),
            _curve(run_dir),
        )


def _fmt(x: float | None, spec: str = ".1f", unit: str = "") -> str:
    return "—" if x is None or not np.isfinite(x) else f"{x:{spec}}{unit}"


def _known(values: list[float | None], how: Any = np.mean) -> tuple[float | None, str]:
    """``how`` over the values that were measured, and a mark when some were not."""
    known = [v for v in values if v is not None]
    if not known:
        return None, ""
    return float(how(known)), "" if len(known) == len(values) else f" ({len(known)} of {len(values)} runs)"


def _row(algorithm: str, records: list[RunRecord]) -> str:
    m = [r.result["metrics"] for r in records]
    per_run = ", ".join(f"{100 * x['Re']:.1f} [{100 * x['Re_ci95'][0]:.1f}, {100 * x['Re_ci95'][1]:.1f}]" for x in m)
    to90, _ = _known([r.summary["to_90pct_of_final"]["samples"] for r in records], np.median)
    to95, _ = _known([r.summary["to_95pct_of_final"]["samples"] for r in records], np.median)
    cpu, cpu_mark = _known([r.resources["cpu_time_s"] for r in records])
    rss, rss_mark = _known([r.resources["peak_rss_mib"] for r in records], max)
    cells = [
        f"**{algorithm}**",
        str(len(records)),
        f"{np.mean([r.summary['samples'] for r in records]):,.0f}",
        per_run,
        over_seeds.aggregates(np.array([x["Re"] for x in m]), ("IQM",))["IQM"].cell(),
        _fmt(100 * float(np.mean([x["R_r"]["mean"] for x in m])), unit=" %"),
        _fmt(100 * float(np.mean([x["R_r"]["worst"] for x in m])), unit=" %"),
        _fmt(float(np.mean([x["t_a"] for x in m])), ".4f"),
        _fmt(to90, ",.0f"),
        _fmt(to95, ",.0f"),
        _fmt(float(np.mean([r.summary["wall_time_s"] for r in records])), ".0f", " s"),
        _fmt(cpu, ".0f", " s") + cpu_mark,
        _fmt(rss, ".0f", " MiB") + rss_mark,
        f"{records[0].summary['network_params'] * 4 / 1024:,.0f} KB",
    ]
    return "| " + " | ".join(cells) + " |"


def _paper_row(algorithm: str, figures: dict[str, float | None]) -> str:
    """The paper's figures (``Task.paper``) of ``algorithm`` as a row of the report's table."""
    re, rr, ta = (figures[k] for k in ("Re", "R_r", "t_a"))
    seconds, kb = PAPER_TABLE5[algorithm]
    cells = [f"paper: {algorithm}", "", "300,000", "", _fmt(None if re is None else 100 * re, unit=" %")]
    cells += [_fmt(None if rr is None else 100 * rr, ".2f", " %"), "", _fmt(ta, ".4f")]
    cells += ["", "", f"{seconds:,} s (6 cores + GPU)", "", "", f"{kb:,} KB"]
    return "| " + " | ".join(cells) + " |"


def plot_curves(groups: dict[str, list[RunRecord]], ceiling: float | None, path: Path, title: str) -> None:
    """Validation Re against training states: the mean over seeds (thick), each seed (thin), and a band
    from the lowest to the highest seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for algorithm, records in groups.items():
        n = min(len(r.curve) for r in records)
        samples = np.array([p["samples"] for p in records[0].curve[:n]])
        re = 100 * np.array([[r.curve[i]["val_re"] for i in range(n)] for r in records])
        (line,) = ax.plot(samples, re.mean(axis=0), lw=2, label=f"{algorithm} (seeds: {len(records)})")
        ax.fill_between(samples, re.min(axis=0), re.max(axis=0), color=line.get_color(), alpha=0.15, lw=0)
        for r in records:
            seed_re = [100 * p["val_re"] for p in r.curve]
            ax.plot([p["samples"] for p in r.curve], seed_re, color=line.get_color(), lw=0.6)
    if ceiling is not None:
        ax.axhline(100 * ceiling, color="k", ls="--", lw=1, label=f"model-based ceiling ({100 * ceiling:.1f} %)")
    ax.set_xlabel("training states")
    ax.set_ylabel("validation Re [%]")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _colors() -> over_seeds.Colors:
    """One colour per algorithm in every rliable plot; the headline algorithms (IRRL and the baselines, in every
    task's plots) take the palette's first, most distinct colours, IRRL's variants the rest."""
    return over_seeds.palette(sorted(ALGORITHMS, key=lambda a: a.startswith("irrl-")))


def _task_sets(by_task: dict[str, dict[str, list[RunRecord]]]) -> list[tuple[str, ...]]:
    """Every set of two or more tasks that some algorithm has finished runs on, the largest first."""
    covered = {tuple(t for t in by_task if a in by_task[t]) for a in ALGORITHMS}
    order = list(TASKS)
    return sorted((c for c in covered if len(c) >= 2), key=lambda c: (-len(c), [order.index(t) for t in c]))


def _scores(by_task: dict[str, dict[str, list[RunRecord]]], algorithm: str, tasks: tuple[str, ...]) -> np.ndarray:
    """Re of ``algorithm``'s runs: a row per seed finished on every one of ``tasks``, a column per task."""
    seeds = set.intersection(*({r.run.seed for r in by_task[t][algorithm]} for t in tasks))
    re = {(r.run.task, r.run.seed): r.result["metrics"]["Re"] for t in tasks for r in by_task[t][algorithm]}
    return np.array([[re[t, s] for t in tasks] for s in sorted(seeds)]).reshape(len(seeds), len(tasks))


def _media(path: Path, report_path: Path, caption: str, alt: str) -> list[str]:
    return [f"![{alt}]({os.path.relpath(path, report_path.parent)})", "", f"*{caption}*", ""]


def _against_baselines(
    scores: dict[str, np.ndarray],
    tasks: tuple[str, ...],
    stem: str,
    budget: Budget,
    report_path: Path,
    media_dir: Path,
) -> list[str]:
    """IRRL's probability of improvement over each baseline in ``scores`` on ``tasks``, and every algorithm's
    performance profile there: the tables, the plots (``media_dir/<stem>_improvement.png``, ``..._profiles.png``)."""
    ids = ", ".join(get_task(t).id for t in tasks)
    baselines = [b for b in scores if b in BASELINES]
    poi = {b: over_seeds.improvement(scores["irrl"], scores[b]) for b in baselines}
    lines = [
        f"Probability of improvement on {ids}: P(IRRL > baseline), the probability that an IRRL run beats a run "
        "of the baseline on a task (ties count half), averaged over the tasks, with its stratified bootstrap "
        "95 % interval; 0.5 is a tie.",
        "",
        "| IRRL against | P(IRRL > baseline) [95 %] | " + " | ".join(get_task(t).id for t in tasks) + " |",
        "|---|---|" + "---|" * len(tasks),
    ]
    for b, (estimate, per_task) in poi.items():
        lines.append(f"| {b} | {estimate.cell(1.0, '.2f')} | " + " | ".join(f"{p:.2f}" for p in per_task) + " |")
    colors = _colors()
    improvement = {b: e for b, (e, _) in poi.items()}
    plot = over_seeds.plot_improvement(
        improvement, "irrl", colors, media_dir / f"{stem}_improvement.png", f"IRRL on {ids}"
    )
    caption = (
        f"Probability that a run of IRRL beats a run of each baseline on a task, averaged over {ids} "
        f"({budget.name} budget), with its stratified bootstrap 95 % interval; left of the dashed line the "
        "baseline is the better."
    )
    lines += ["", *_media(plot, report_path, caption, f"probability of improvement on {ids}")]
    curves = {a: over_seeds.profile(x) for a, x in scores.items()}
    title = f"Performance profiles on {ids}"
    plot = over_seeds.plot_profiles(curves, colors, media_dir / f"{stem}_profiles.png", title)
    caption = (
        f"Performance profiles on {ids} ({budget.name} budget): the fraction of all runs (seeds x tasks) whose Re "
        "exceeds each threshold τ, with stratified bootstrap 95 % bands; a curve above another is better at "
        "every threshold."
    )
    lines += _media(plot, report_path, caption, f"performance profiles on {ids}")
    return lines


def over_tasks(
    by_task: dict[str, dict[str, list[RunRecord]]], budget: Budget, report_path: Path, media_dir: Path
) -> list[str]:
    """The report's statistics over seeds and tasks together (rliable): IQM, mean and median with their intervals
    on every set of tasks that some algorithm has runs on; on the largest, IRRL's probability of improvement over
    each baseline and the performance profiles. Their plots go to ``media_dir``."""
    sets = _task_sets(by_task)
    if not sets:
        return []
    lines = [
        "### Over seeds and tasks",
        "",
        f"rliable's estimates (Agarwal et al., 2021) over the {len(budget.seeds)} training seeds of every task: "
        "the IQM is the mean of the middle half of all runs (25 % trimmed at each end), the mean and the median are "
        "those of the per-task means; each interval is a percentile stratified bootstrap 95 % interval (runs "
        f"resampled within each task; {over_seeds.BOOTSTRAP_REPS:,} resamples, seed {over_seeds.BOOTSTRAP_SEED}). "
        "A run is one trained policy's `Re` on the public seed; an algorithm counts the seeds finished on every "
        "task of the set.",
        "",
    ]
    for i, tasks in enumerate(sets):
        ids = ", ".join(get_task(t).id for t in tasks)
        algorithms = [a for a in ALGORITHMS if all(a in by_task[t] for t in tasks)]
        scores = {a: x for a in algorithms if len(x := _scores(by_task, a, tasks))}
        estimates = {a: over_seeds.aggregates(x) for a, x in scores.items()}
        lines += [
            f"#### {ids}",
            "",
            "| algorithm | seeds x tasks | Re IQM [95 %] | Re mean [95 %] | Re median [95 %] |",
            "|---|---|---|---|---|",
        ]
        for a, x in scores.items():
            cells = [f"**{a}**", f"{x.shape[0]} x {x.shape[1]}", *(estimates[a][m].cell() for m in over_seeds.METRICS)]
            lines.append("| " + " | ".join(cells) + " |")
        stem = f"reproduce_{budget.name}_{'-'.join(tasks)}"
        colors = _colors()
        plot = over_seeds.plot_intervals(estimates, colors, media_dir / f"{stem}_intervals.png", f"Re on {ids}")
        caption = (
            f"IQM, mean and median of Re over the training seeds and tasks {ids} ({budget.name} budget): the black "
            "line is the estimate, the bar its stratified bootstrap 95 % interval."
        )
        lines += ["", *_media(plot, report_path, caption, f"interval estimates on {ids}")]
        if i == 0 and "irrl" in scores and any(b in BASELINES for b in scores):
            lines += _against_baselines(scores, tasks, stem, budget, report_path, media_dir)
    return lines


def report(runs: list[Run], budget: Budget, out: Path, report_path: Path, media_dir: Path) -> str:
    """The markdown of the comparison (and its plots in ``media_dir``) for every finished run."""
    finished = [r for r in runs if _finished(out / "runs" / r.name)]
    missing = [r.name for r in runs if r not in finished]
    records = [RunRecord.load(r, out / "runs" / r.name) for r in finished]
    media_dir.mkdir(parents=True, exist_ok=True)
    lines = [BEGIN, f"## Reproduction: `football-bench reproduce --budget {budget.name}`", ""]
    if budget.name == "smoke":
        lines += [
            "> **SMOKE BUDGET: these figures are not results.** Every run got "
            f"{budget.total_samples:,} training states; the smoke run only shows that the machinery works.",
            "",
        ]
    lines += [
        f"Budget per run: {budget.total_samples:,} training states or {budget.time_budget_s:.0f} s of training, "
        f"whichever comes first; validation every {budget.eval_every_samples:,} states on "
        f"{budget.n_validation_states:,} states of the validation seed; {len(budget.seeds)} training seeds "
        f"({', '.join(map(str, budget.seeds))}: the {budget.name} budget's `seeds`). Each trained policy is evaluated "
        f"by the harness on the public seed. {len(finished)} of {len(runs)} runs finished"
        + (f"; not yet: {', '.join(missing)}." if missing else "."),
        "",
        "Columns: `Re` of each run with its Wilson 95 % interval; the interquartile mean (IQM) of `Re` over seeds "
        f"with a percentile bootstrap 95 % interval over seeds (rliable, {over_seeds.BOOTSTRAP_REPS:,} resamples, "
        f"seed {over_seeds.BOOTSTRAP_SEED}; with 3 seeds the IQM trims nothing and is the mean, and the interval "
        "spans the seeds: three draws of the lowest seed have probability 1/27 > 2.5 %); `R_r` "
        "mean and worst state, `t_a` [s/m], states trained: means over seeds; states to 90 / 95 % of the final "
        "validation Re: "
        "median over seeds; wall and CPU time of training: mean over seeds; peak memory (RSS) of the training "
        "process: the largest; network weights: every network the learner keeps (actor, critics, target copies), "
        "float32. The statistics over seeds and tasks together follow the tasks' sections.",
        "",
    ]
    header = (
        "| algorithm | seeds | states trained | Re per run [Wilson 95 %] | Re IQM [bootstrap 95 %] | R_r mean "
        "| R_r worst | t_a | states to 90 % | states to 95 % | wall time | CPU time | peak memory | network weights |"
    )
    by_task: dict[str, dict[str, list[RunRecord]]] = {}
    for task in TASKS:
        by_algorithm: dict[str, list[RunRecord]] = {}
        for rec in records:
            if rec.run.task == task:
                by_algorithm.setdefault(rec.run.algorithm, []).append(rec)
        if not by_algorithm:
            continue
        by_task[task] = by_algorithm
        task_id = get_task(task).id
        ceiling = (ceiling_metrics(task) or {}).get("Re")
        lines += [f"### {task_id}", "", header, "|" + "---|" * 14]
        for algorithm in ALGORITHMS:
            if algorithm in by_algorithm:
                lines.append(_row(algorithm, by_algorithm[algorithm]))
        paper = get_task(task).paper
        lines += [_paper_row(label.lower(), figures) for label, figures in (paper or {}).items()]
        if ceiling is not None:
            lines.append(f"| model-based ceiling (`agents/planner.py`) | | | | {100 * ceiling:.1f} % |" + " |" * 9)
        if paper is None:
            lines += ["", f"{NO_PAPER.capitalize()}."]
        plot = media_dir / f"reproduce_{budget.name}_{task}.png"
        title = f"{task_id}: validation Re over training seeds ({budget.name} budget)"
        plot_curves({a: by_algorithm[a] for a in ALGORITHMS if a in by_algorithm}, ceiling, plot, title)
        rel = os.path.relpath(plot, report_path.parent)
        lines += ["", f"![{task_id} learning curves]({rel})", ""]
    lines += over_tasks(by_task, budget, report_path, media_dir)
    kept = out.relative_to(REPO) if out.is_relative_to(REPO) else out
    lines += [
        f"Regenerate: `football-bench reproduce --budget {budget.name}` (finished runs are kept in `{kept}/runs/`, "
        "so it trains only what is missing; `--report-only` rewrites this section from them).",
        END,
    ]
    return "\n".join(lines) + "\n"


def write_report(text: str, path: Path) -> None:
    """Replace the reproduction block of ``path`` (between its markers), or write the file."""
    old = path.read_text() if path.is_file() else ""
    if BEGIN in old and END in old:
        text = old[: old.index(BEGIN)] + text.rstrip("\n") + old[old.index(END) + len(END) :]
    elif old:
        text = old.rstrip("\n") + "\n\n" + text
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)


def reproduce(
    budget: str,
    out: Path | None = None,
    report_path: Path | None = None,
    jobs: int = 1,
    algorithms: tuple[str, ...] | None = None,
    tasks: tuple[str, ...] | None = None,
    seeds: tuple[int, ...] | None = None,
    report_only: bool = False,
    backend: str = "local",
    address: str | None = None,
    storage: str | None = None,
) -> tuple[Path, list[str]]:
    """Run (or continue) a reproduction and write its report; returns the report's path and the failed runs.
    ``storage`` (a path, or a ``file://`` URI, every worker sees) holds the runs instead of ``out``."""
    if budget not in BUDGETS:
        raise ValueError(f"unknown budget {budget!r}; choose one of {', '.join(BUDGETS)}.")
    check_backend(backend, address)
    b = BUDGETS[budget] if seeds is None else replace(BUDGETS[budget], seeds=seeds)
    out = out or (REPO / "results" / "reproduce-full" if budget == "full" else REPO / "runs" / "reproduce-smoke")
    out = storage_path(storage) if storage is not None else out
    report_path = report_path or (REPO / "docs" / "results.md" if budget == "full" else out / "results.md")
    media_dir = REPO / "docs" / "media" if report_path == REPO / "docs" / "results.md" else report_path.parent
    runs = plan(b, algorithms or ALGORITHMS, tasks or tuple(TASKS))
    failed: list[str] = []
    if not report_only:
        out.mkdir(parents=True, exist_ok=True)
        with open(out / ".lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ValueError(
                    f"another `reproduce` is training into {out}; wait for it, or pass --report-only "
                    "to write the report from the runs finished so far."
                ) from None
            failed = execute(runs, b, out, jobs, backend, address)
    write_report(report(runs, b, out, report_path, media_dir), report_path)
    _log(f"report written to {report_path}")
    return report_path, failed


__all__ = ["ALGORITHMS", "BUDGETS", "Budget", "Run", "reproduce", "trains_on"]
