"""Training runs: validation, checkpoints and resume, learning curves, progress.

A run directory holds ``config.json`` (every hyperparameter of the run), ``curve.csv``
(samples, wall time, validation Re and reward, ...), ``curve.png``, ``checkpoint.pt``
(everything needed to resume exactly) and, at the end, ``policy.pt`` and ``summary.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from football_bench.algorithms.irrl import IRRL, IRRLConfig
from football_bench.algorithms.problem import TaskProblem

CURVE_FIELDS = ("samples", "wall_time_s", "val_re", "val_reward", "train_success", "critic_loss", "noise_std")


def validate(learner: IRRL, problem: TaskProblem, n: int, seed: int) -> tuple[float, float]:
    """Greedy policy on ``n`` validation states, one flight each; the same states and flights every time."""
    states_rng, flights_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    states = problem.sample_states(states_rng, n)
    rewards, success = problem.score(states, learner.act(states), flights_rng, 1)
    return float(success.mean()), float(rewards.mean())


def _atomic_save(obj: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def plot_curve(rows: list[dict[str, float]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = [r["samples"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(samples, [100 * r["val_re"] for r in rows], marker="o", ms=3, label="validation Re")
    ax.set_xlabel("training states")
    ax.set_ylabel("validation Re [%]")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(samples, [r["val_reward"] for r in rows], color="tab:orange", alpha=0.7, label="validation reward")
    ax2.set_ylabel("mean reward")
    fig.legend(loc="center right", bbox_to_anchor=(0.86, 0.3), fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def time_to_fraction(rows: list[dict[str, float]], fraction: float) -> dict[str, float | None]:
    """The first validation point at which Re reached ``fraction`` of the final Re."""
    final = rows[-1]["val_re"]
    for r in rows:
        if r["val_re"] >= fraction * final:
            return {"samples": r["samples"], "wall_time_s": r["wall_time_s"]}
    return {"samples": None, "wall_time_s": None}


def train_irrl(config: IRRLConfig, run_dir: str | Path, resume: bool = False, progress: bool = True) -> dict:
    """Train IRRL under ``config`` into ``run_dir``; returns the run's summary."""
    run_dir = Path(run_dir)
    checkpoint = run_dir / "checkpoint.pt"
    if checkpoint.exists() and not resume:
        raise ValueError(f"{run_dir} already holds a run; pass --resume to continue it, or choose another --out.")
    if resume and not checkpoint.exists():
        raise ValueError(f"{run_dir} holds no checkpoint to resume from.")
    run_dir.mkdir(parents=True, exist_ok=True)
    problem = TaskProblem(config.task, config.engine)
    learner = IRRL(config, problem)
    rows: list[dict[str, float]] = []
    elapsed = 0.0
    if resume:
        saved = torch.load(checkpoint, weights_only=False)
        budget = {"total_samples", "time_budget_s"}  # a resumed run may be given more of these, nothing else
        mismatch = sorted(
            k for k, v in dataclasses.asdict(config).items() if k not in budget and saved["config"][k] != v
        )
        if mismatch:
            raise ValueError(
                f"{run_dir}: the checkpoint was made with other settings ({', '.join(mismatch)}); resume with the "
                "same ones (only --total-samples and --time-budget may change)."
            )
        learner.load_state_dict(saved["learner"])
        rows, elapsed = saved["curve"], saved["elapsed_s"]
    (run_dir / "config.json").write_text(json.dumps(dataclasses.asdict(config), indent=1) + "\n")

    def record(stats: dict[str, float]) -> None:
        val_re, val_reward = validate(learner, problem, config.n_validation_states, config.validation_seed)
        rows.append(
            {
                "samples": learner.samples,
                "wall_time_s": round(elapsed + time.perf_counter() - start, 3),
                "val_re": val_re,
                "val_reward": val_reward,
                "train_success": stats.get("train_success", 0.0),
                "critic_loss": stats.get("critic_loss", 0.0),
                "noise_std": config.noise_std(learner.samples),
            }
        )
        with open(run_dir / "curve.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
            writer.writeheader()
            writer.writerows(rows)
        plot_curve(rows, run_dir / "curve.png", f"IRRL on {problem.task.id} ({config.setting}, K={config.repeats})")

    def save() -> None:
        _atomic_save(
            {
                "config": dataclasses.asdict(config),
                "learner": learner.state_dict(),
                "curve": rows,
                "elapsed_s": elapsed + time.perf_counter() - start,
            },
            checkpoint,
        )

    start = time.perf_counter()
    if not rows:
        record({})
    next_eval = (learner.samples // config.eval_every_samples + 1) * config.eval_every_samples
    bar = tqdm(
        total=config.total_samples,
        initial=learner.samples,
        unit="state",
        disable=not progress,
        file=sys.stderr,
        desc=f"IRRL {problem.task.id}",
    )
    stats: dict[str, float] = {}
    while learner.samples < config.total_samples and elapsed + time.perf_counter() - start < config.time_budget_s:
        before = learner.samples
        stats = learner.iteration()
        bar.update(learner.samples - before)
        if learner.samples >= next_eval:
            record(stats)
            save()
            next_eval += config.eval_every_samples
            bar.set_postfix(val_Re=f"{100 * rows[-1]['val_re']:.1f}%", noise=f"{config.noise_std(learner.samples):.3f}")
    bar.close()
    if rows[-1]["samples"] != learner.samples:
        record(stats)
    save()
    torch.save(learner.policy_weights(), run_dir / "policy.pt")
    summary = {
        "task": problem.task.id,
        "setting": config.setting,
        "repeats": config.repeats,
        "target_networks": config.target_networks,
        "samples": learner.samples,
        "wall_time_s": rows[-1]["wall_time_s"],
        "final_val_re": rows[-1]["val_re"],
        "best_val_re": max(r["val_re"] for r in rows),
        "to_90pct_of_final": time_to_fraction(rows, 0.90),
        "to_95pct_of_final": time_to_fraction(rows, 0.95),
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
