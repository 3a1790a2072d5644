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
from football_bench.tasks import Outline, Task

OK, MISS = "tab:green", "tab:red"


def _draw(ax: plt.Axes, outlines: tuple[Outline, ...]) -> None:
    """The task's target shapes (``Task.outlines``)."""
    for o in outlines:
        style = {"fill": False, "lw": 1.5, **({"ls": "--", "color": "grey"} if o.dashed else {})}
        if o.kind == "circle":
            ax.add_patch(Circle(o.xy, o.size[0], **style))
        else:
            ax.add_patch(Rectangle(o.xy, o.size[0], o.size[1], **style))


def landing_plot(task: Task, result: Result, path: Path) -> Path:
    """Where the test kicks ended against the task's target (``Task.end_view``), successes and misses;
    the flights the view does not place are counted by event."""
    d = result.details
    states, out = d["test_states"], d["test"].reshape(len(d["test_states"]))
    view = task.end_view(states, out)
    success, placed = out.success, view.placed
    fig, ax = plt.subplots(figsize=(6.5, 6))
    miss = placed & ~success
    ax.scatter(*view.points[miss].T, s=8, c=MISS, alpha=0.6, label=f"miss ({miss.sum()})")
    ax.scatter(*view.points[success].T, s=8, c=OK, alpha=0.6, label=f"success ({success.sum()})")
    _draw(ax, task.outlines())
    if view.limits is not None:
        ax.set_xlim(*view.limits[0])
        ax.set_ylim(*view.limits[1])
    ax.set_aspect("equal")
    ax.set_xlabel(view.xlabel)
    ax.set_ylabel(view.ylabel)
    if not placed.all():
        events = out.event_names()[~placed]
        counts = ", ".join(f"{name} {n}" for name, n in zip(*np.unique(events, return_counts=True), strict=True))
        ax.text(0.02, 0.97, f"{view.unplaced}: {counts}", transform=ax.transAxes, va="top", fontsize=8)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"{task.id}: {result.doc['agent']['name']}, {len(states)} test kicks, Re = {100 * result.re:.1f} %")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def reliability_plot(task: Task, result: Result, path: Path) -> Path:
    """Where each reliability state's flights of its one kick ended, against the target and the state's parts."""
    d = result.details
    states, out = d["reliability_states"], d["reliability"]
    labels = result.metrics["R_r"]["labels"]
    n_flights = out.success.shape[1]
    fig, axes = plt.subplots(1, len(states), figsize=(3.6 * len(states), 3.8), squeeze=False, layout="constrained")
    for i, ax in enumerate(axes[0]):
        one = out.row(i)
        view = task.end_view(np.repeat(states[i : i + 1], n_flights, axis=0), one)
        success = one.success
        ax.scatter(*view.points[~success].T, s=6, c=MISS, alpha=0.6, label="miss")
        ax.scatter(*view.points[success].T, s=6, c=OK, alpha=0.6, label="success")
        _draw(ax, task.outlines(states[i]))
        ax.set_aspect("equal")
        ax.set_xlabel(view.xlabel)
        ax.set_ylabel(view.ylabel)
        ax.set_title(f"{labels[i]}: {100 * success.mean():.1f} %", fontsize=9)
    axes[0][0].legend(loc="upper right", fontsize=7, markerscale=2)
    fig.suptitle(f"{task.id}: {result.doc['agent']['name']}, {n_flights} flights of one kick per state")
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
