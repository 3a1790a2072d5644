"""Pictures of an evaluation (matplotlib): where the test kicks ended against their targets,
and how the 200 flights of each reliability state spread."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle

from football_bench.evaluation.harness import Result
from football_bench.tasks import Task
from football_bench.tasks.chip_v0 import GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M, WALL_HALF_WIDTH_M
from football_bench.tasks.pass_v0 import SUCCESS_DELTA, runner_destination

OK, MISS = "tab:green", "tab:red"


def _pass_relative_miss(states: np.ndarray, end: np.ndarray, t_f: np.ndarray) -> np.ndarray:
    """(end - destination) / |take-off - destination|: success is inside the circle of radius 0.05."""
    dest = runner_destination(states, t_f)
    return (end - dest)[:, :2] / np.linalg.norm(states[:, :3] - dest, axis=1, keepdims=True)


def _goal_frame(ax: plt.Axes) -> None:
    ax.add_patch(Rectangle((-GOAL_HALF_WIDTH_M, 0), 2 * GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M, fill=False, lw=2))
    ax.set_xlabel("x at the goal line [m]")
    ax.set_ylabel("z at the goal line [m]")
    ax.set_aspect("equal")


def landing_plot(task: Task, result: Result, path: Path) -> Path:
    d = result.details
    states, out = d["test_states"], d["test"]
    success = out.success[:, 0]
    fig, ax = plt.subplots(figsize=(6.5, 6))
    if task.name == "pass":
        rel = _pass_relative_miss(states, out.end_pos_m[:, 0], out.t_f_s[:, 0])
        ax.scatter(*rel[~success].T, s=6, c=MISS, alpha=0.5, label=f"miss ({(~success).sum()})")
        ax.scatter(*rel[success].T, s=6, c=OK, alpha=0.6, label=f"success ({success.sum()})")
        ax.add_patch(Circle((0, 0), SUCCESS_DELTA, fill=False, lw=1.5))
        ax.set_xlim(-0.5, 0.5)
        ax.set_ylim(-0.5, 0.5)
        ax.set_aspect("equal")
        ax.set_xlabel("(landing - runner) x / take-off distance")
        ax.set_ylabel("(landing - runner) y / take-off distance")
    else:
        goal = out.event[:, 0] == 3
        end = out.end_pos_m[:, 0]
        ax.scatter(
            end[goal & ~success, 0],
            end[goal & ~success, 2],
            s=8,
            c=MISS,
            alpha=0.6,
            label=f"goal plane, off target ({(goal & ~success).sum()})",
        )
        ax.scatter(end[success, 0], end[success, 2], s=8, c=OK, alpha=0.6, label=f"goal ({success.sum()})")
        _goal_frame(ax)
        ax.set_xlim(-12, 12)
        ax.set_ylim(0, 8)
        others = {name: int(np.sum(out.event_names()[:, 0] == name)) for name in ("wall", "ground", "ceiling")}
        ax.text(
            0.02,
            0.97,
            "not at the goal plane: " + ", ".join(f"{k} {v}" for k, v in others.items()),
            transform=ax.transAxes,
            va="top",
            fontsize=8,
        )
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"{task.id}: {result.doc['agent']['name']}, {len(states)} test kicks, Re = {100 * result.re:.1f} %")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def reliability_plot(task: Task, result: Result, path: Path) -> Path:
    d = result.details
    states, out = d["reliability_states"], d["reliability"]
    labels = result.metrics["R_r"]["labels"]
    fig, axes = plt.subplots(1, len(states), figsize=(3.6 * len(states), 3.8), squeeze=False)
    for i, ax in enumerate(axes[0]):
        success = out.success[i]
        if task.name == "pass":
            rel = _pass_relative_miss(
                np.repeat(states[i : i + 1], len(success), axis=0), out.end_pos_m[i], out.t_f_s[i]
            )
            ax.scatter(*rel[~success].T, s=6, c=MISS, alpha=0.6)
            ax.scatter(*rel[success].T, s=6, c=OK, alpha=0.6)
            ax.add_patch(Circle((0, 0), SUCCESS_DELTA, fill=False))
            lim = max(0.1, float(np.abs(rel).max()) * 1.1)
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
        else:
            end = out.end_pos_m[i]
            wall = out.event[i] == 2
            ax.scatter(end[~success, 0], end[~success, 2], s=6, c=MISS, alpha=0.6)
            ax.scatter(end[success, 0], end[success, 2], s=6, c=OK, alpha=0.6)
            _goal_frame(ax)
            x_w = states[i, 4]
            if wall.any():
                ax.add_patch(
                    Rectangle(
                        (x_w - WALL_HALF_WIDTH_M, 0),
                        2 * WALL_HALF_WIDTH_M,
                        2 * states[i, 6],
                        fill=False,
                        ls="--",
                        color="grey",
                    )
                )
        ax.set_title(f"{labels[i]}: {100 * success.mean():.1f} %", fontsize=9)
    fig.suptitle(f"{task.id}: {result.doc['agent']['name']}, {out.success.shape[1]} flights of one kick per state")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def evaluation_plots(task: Task, result: Result, out_dir: str | Path) -> list[Path]:
    """The landing scatter and the reliability spread of an evaluation, as PNG files in ``out_dir``."""
    if result.details is None:
        raise ValueError("this result carries no flight details (it was read from a file); evaluate again to plot.")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{result.doc['agent']['name']}_{task.name}"
    return [
        landing_plot(task, result, out_dir / f"{stem}_landing.png"),
        reliability_plot(task, result, out_dir / f"{stem}_reliability.png"),
    ]
