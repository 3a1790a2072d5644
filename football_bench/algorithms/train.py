"""Training runs: validation, checkpoints and resume, learning curves, progress.

A run directory holds ``config.json`` (every hyperparameter of the run), ``curve.csv``
(samples, wall time, validation Re and reward, ...), ``curve.png``, TensorBoard event files in
``tensorboard/`` (``tensorboard --logdir runs``), a checkpoint (everything needed to resume)
and, at the end, ``policy.pt`` (what an agent acts with) and ``summary.json``. With
``wandb=True`` the same scalars go to Weights & Biases too (its files in ``wandb/``). IRRL and
the Stable-Baselines3 baselines share this layout.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import pickle
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from tqdm import tqdm

from football_bench.algorithms.irrl import IRRL, IRRLConfig
from football_bench.algorithms.problem import DeviceTaskProblem, OneStepProblem, TaskProblem, resolve_device
from football_bench.evaluation.contract import task_spec
from football_bench.kicks import load_start_agent

CURVE_FIELDS = ("samples", "wall_time_s", "val_re", "val_reward", "train_success", "critic_loss", "noise_std")
SCALARS = {
    "val_re": "validation/Re",
    "val_reward": "validation/mean_reward",
    "train_success": "train/success_rate",
    "critic_loss": "train/critic_loss",
    "noise_std": "train/noise_std",
    "wall_time_s": "time/wall_time_s",
}
"""The curve's fields as TensorBoard and W&B name them (its ``samples``: their step)."""
TENSORBOARD_DIR = "tensorboard"
BUDGET_FIELDS = frozenset({"total_samples", "time_budget_s"})
"""The settings a resumed run may change: it may be given more samples or more time, nothing else."""

Act = Callable[[np.ndarray], np.ndarray]


def validation_rngs(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The validation seed's two streams: states, and the flights' physical parameters."""
    states_rng, flights_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    return states_rng, flights_rng


def validate(act: Act, problem: OneStepProblem, n: int, seed: int) -> tuple[float, float]:
    """Greedy policy on ``n`` validation states, one flight each; the same states and flights every time."""
    states_rng, flights_rng = validation_rngs(seed)
    states = problem.sample_states(states_rng, n)
    rewards, success = problem.score(states, act(states), flights_rng, 1)
    return float(success.mean()), float(rewards.mean())


def load_checkpoint(path: Path) -> dict[str, Any]:
    """A run's checkpoint, loaded with ``weights_only=True``: tensors and plain data only, never
    an object whose unpickling could run code."""
    try:
        return torch.load(path, weights_only=True)
    except pickle.UnpicklingError as exc:
        reason = str(exc).strip().splitlines()[0]
        raise ValueError(
            f"{path}: holds more than tensors and plain data, so it is not loaded (unpickling it could run code): "
            f"{reason}. Train the run again with this football-bench."
        ) from None


def atomic_save(obj: Any, path: Path) -> None:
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


def check_run_dir(run_dir: Path, resume: bool) -> Path:
    """Refuse to overwrite a run, or to resume one that is not there; returns the run's ``checkpoint.pt``."""
    checkpoint = run_dir / "checkpoint.pt"
    if checkpoint.exists() and not resume:
        raise ValueError(f"{run_dir} already holds a run; pass --resume to continue it, or choose another --out.")
    if resume and not checkpoint.exists():
        raise ValueError(f"{run_dir} holds no checkpoint to resume from.")
    run_dir.mkdir(parents=True, exist_ok=True)
    return checkpoint


def check_same_settings(run_dir: Path, saved: dict[str, Any], config: Any) -> None:
    """Refuse to resume a checkpoint made with other settings than the dataclass ``config``'s. A setting the
    checkpoint predates counts as its default (what such a run trained with)."""
    defaults = {f.name: f.default for f in dataclasses.fields(config) if f.default is not dataclasses.MISSING}
    current = dataclasses.asdict(config)
    mismatch = sorted(k for k, v in current.items() if k not in BUDGET_FIELDS and saved.get(k, defaults.get(k)) != v)
    if mismatch:
        raise ValueError(
            f"{run_dir}: the checkpoint was made with other settings ({', '.join(mismatch)}); resume with the "
            "same ones (only --total-samples and --time-budget may change)."
        )


class ScalarLog(Protocol):
    """Somewhere a run's validation points go besides ``curve.csv``."""

    def write(self, step: int, scalars: dict[str, float]) -> None: ...

    def close(self) -> None: ...


class TensorBoardLog:
    """Event files in the run's ``tensorboard/``, written by torch's ``SummaryWriter`` (a resumed run adds a file)."""

    def __init__(self, run_dir: Path) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.writer = SummaryWriter(str(run_dir / TENSORBOARD_DIR))

    def write(self, step: int, scalars: dict[str, float]) -> None:
        for name, value in scalars.items():
            self.writer.add_scalar(name, value, step)
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def require_wandb() -> Any:
    """The ``wandb`` module, or a clear error saying how to install it."""
    try:
        import wandb
    except ImportError:
        raise ValueError(
            "--wandb needs Weights & Biases, which is not installed: pip install 'football-bench[wandb]' "
            "(set WANDB_MODE=offline to keep the run on this machine)."
        ) from None
    return wandb


class WandbLog:
    """The run's scalars to Weights & Biases (project ``$WANDB_PROJECT``, default ``football-bench``), its files in
    the run's ``wandb/``; the W&B run id is kept in ``wandb-id`` so that a resumed run continues the same W&B run."""

    def __init__(self, run_dir: Path, config: dict[str, Any]) -> None:
        wandb = require_wandb()
        id_file = run_dir / "wandb-id"
        run_id = id_file.read_text().strip() if id_file.is_file() else os.urandom(4).hex()
        id_file.write_text(run_id + "\n")
        project = os.environ.get("WANDB_PROJECT", "football-bench")
        self.run = wandb.init(
            project=project, name=run_dir.name, id=run_id, resume="allow", dir=str(run_dir), config=config
        )

    def write(self, step: int, scalars: dict[str, float]) -> None:
        self.run.log(scalars, step=step)

    def close(self) -> None:
        self.run.finish()


class Curve:
    """A run's learning curve: validation points written to ``curve.csv`` and ``curve.png`` as they come."""

    def __init__(
        self,
        run_dir: Path,
        title: str,
        rows: list[dict[str, float]],
        elapsed_s: float,
        logs: list[ScalarLog],
    ) -> None:
        self.run_dir, self.title, self.rows, self.logs = run_dir, title, rows, logs
        self._before_s, self._start = elapsed_s, time.perf_counter()

    @property
    def elapsed_s(self) -> float:
        """Wall time of the run so far, earlier sessions of a resumed run included."""
        return self._before_s + time.perf_counter() - self._start

    def record(self, samples: int, val: tuple[float, float], stats: dict[str, float]) -> None:
        self.rows.append(
            {
                "samples": samples,
                "wall_time_s": round(self.elapsed_s, 3),
                "val_re": val[0],
                "val_reward": val[1],
                **{k: float(stats.get(k, math.nan)) for k in CURVE_FIELDS[4:]},
            }
        )
        with open(self.run_dir / "curve.csv", "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=CURVE_FIELDS)
            writer.writeheader()
            writer.writerows(self.rows)
        plot_curve(self.rows, self.run_dir / "curve.png", self.title)
        row = self.rows[-1]
        scalars = {name: row[field] for field, name in SCALARS.items() if math.isfinite(row[field])}
        for log in self.logs:
            log.write(samples, scalars)

    def postfix(self, **extra: str) -> dict[str, str]:
        """The progress bar's postfix: the last validation point's Re and mean reward, and ``extra``."""
        row = self.rows[-1]
        return {"val_Re": f"{100 * row['val_re']:.1f}%", "val_reward": f"{row['val_reward']:.3f}", **extra}

    def summary(self, **fields: Any) -> dict[str, Any]:
        """Write and return ``summary.json``: ``fields`` and the curve's final, best and 90 / 95 % points."""
        summary = {
            **fields,
            "samples": self.rows[-1]["samples"],
            "wall_time_s": self.rows[-1]["wall_time_s"],
            "final_val_re": self.rows[-1]["val_re"],
            "best_val_re": max(r["val_re"] for r in self.rows),
            "to_90pct_of_final": time_to_fraction(self.rows, 0.90),
            "to_95pct_of_final": time_to_fraction(self.rows, 0.95),
        }
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
        for log in self.logs:
            log.close()
        return summary


SUMMARY_LABELS = {
    "algorithm": "algorithm",
    "task": "task",
    "setting": "setting",
    "repeats": "flights per (state, action), K",
    "target_networks": "target networks",
    "seed": "seed",
    "network_params": "network parameters",
    "samples": "training states",
    "wall_time_s": "wall time",
    "final_val_re": "final validation Re",
    "best_val_re": "best validation Re",
    "to_90pct_of_final": "to 90 % of the final Re",
    "to_95pct_of_final": "to 95 % of the final Re",
}
"""``summary.json``'s fields as the end-of-training table names them, in its order."""


def _summary_value(key: str, value: Any) -> str:
    if key.endswith("_val_re"):
        return f"{100 * value:.1f} %"
    if key == "wall_time_s":
        return f"{value:,.0f} s"
    if isinstance(value, dict):  # a point of the curve: states and wall time
        if value["samples"] is None:
            return "never"
        return f"{value['samples']:,} states, {value['wall_time_s']:,.0f} s"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return f"{value:,}" if isinstance(value, int) else str(value)


def format_summary(summary: dict[str, Any]) -> str:
    """A run's summary as a two-column table: what ``train`` prints at the end (``summary.json`` has it all)."""
    keys = [k for k in SUMMARY_LABELS if k in summary] + [k for k in summary if k not in SUMMARY_LABELS]
    width = max(len(SUMMARY_LABELS.get(k, k)) for k in keys)
    return "\n".join(f"{SUMMARY_LABELS.get(k, k):<{width}}  {_summary_value(k, summary[k])}" for k in keys)


def progress_bar(total: int, initial: int, progress: bool, desc: str) -> tqdm:
    return tqdm(total=total, initial=initial, unit="state", disable=not progress, file=sys.stderr, desc=desc)


def train_irrl(
    config: IRRLConfig, run_dir: str | Path, resume: bool = False, progress: bool = True, wandb: bool = False
) -> dict:
    """Train IRRL under ``config`` into ``run_dir`` (``wandb``: its scalars to Weights & Biases too); returns the
    run's summary."""
    if wandb:
        require_wandb()
    run_dir = Path(run_dir)
    device = resolve_device(config.device)
    checkpoint = check_run_dir(run_dir, resume)
    problem = TaskProblem(config.task, config.engine)  # validation: on the host, the fast engine, wherever it trains
    learner = IRRL(config, problem if device is None else DeviceTaskProblem(config.task, device))
    rows: list[dict[str, float]] = []
    elapsed = 0.0
    if resume:
        saved = load_checkpoint(checkpoint)
        check_same_settings(run_dir, saved["config"], config)
        learner.load_state_dict(saved["learner"])
        rows, elapsed = saved["curve"], saved["elapsed_s"]
    elif config.start_agent:
        began = time.perf_counter()
        start = load_start_agent(config.start_agent, task_spec(problem.task))
        loss = learner.fit_actor(start.agent.act)
        elapsed = time.perf_counter() - began  # the fit is part of the run's training time
        if progress:
            print(f"actor fitted to {start.path} in {elapsed:.0f} s (MSE {loss:.2e})", file=sys.stderr)
        start_record = {"file": config.start_agent, "sha256": start.sha256, "fit_mse": loss, "fit_s": elapsed}
        (run_dir / "start_agent.json").write_text(json.dumps(start_record, indent=1) + "\n")
    (run_dir / "config.json").write_text(json.dumps(dataclasses.asdict(config), indent=1) + "\n")
    logs: list[ScalarLog] = [TensorBoardLog(run_dir)]
    if wandb:
        logs.append(WandbLog(run_dir, dataclasses.asdict(config)))
    curve = Curve(run_dir, f"IRRL on {problem.task.id} ({config.setting}, K={config.repeats})", rows, elapsed, logs)

    def record(stats: dict[str, float]) -> None:
        val = validate(learner.act, problem, config.n_validation_states, config.validation_seed)
        curve.record(learner.samples, val, {**stats, "noise_std": config.noise_std(learner.samples)})

    def save() -> None:
        atomic_save(
            {
                "config": dataclasses.asdict(config),
                "learner": learner.state_dict(),
                "curve": curve.rows,
                "elapsed_s": curve.elapsed_s,
            },
            checkpoint,
        )

    if not curve.rows:
        record({})
    next_eval = (learner.samples // config.eval_every_samples + 1) * config.eval_every_samples
    bar = progress_bar(config.total_samples, learner.samples, progress, f"IRRL {problem.task.id}")
    stats: dict[str, float] = {}
    while learner.samples < config.total_samples and curve.elapsed_s < config.time_budget_s:
        before = learner.samples
        stats = learner.iteration()
        bar.update(learner.samples - before)
        if learner.samples >= next_eval:
            record(stats)
            save()
            next_eval += config.eval_every_samples
            bar.set_postfix(curve.postfix(noise=f"{config.noise_std(learner.samples):.3f}"))
    bar.close()
    if curve.rows[-1]["samples"] != learner.samples:
        record(stats)
    save()
    torch.save(learner.policy_weights(), run_dir / "policy.pt")
    return curve.summary(
        algorithm="irrl",
        task=problem.task.id,
        setting=config.setting,
        repeats=config.repeats,
        target_networks=config.target_networks,
        seed=config.seed,
        network_params=learner.network_params(),
    )
