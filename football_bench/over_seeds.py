"""Statistics over training seeds and tasks, through rliable (Agarwal et al., 2021), and their pictures.

Scores are success rates Re in [0, 1], a matrix of runs (training seeds) by tasks. Estimates: the
interquartile mean (IQM: the middle half of all runs), the mean and the median of the per-task means,
each with a percentile stratified bootstrap interval (runs resampled within each task); the probability
that a run of one algorithm beats a run of another on a task, averaged over tasks; performance
profiles (the fraction of runs whose Re exceeds each threshold), with bootstrap bands.

rliable's bootstrap draws from numpy's global generator (``np.random.choice``, whatever its
``random_state`` says), so every estimate seeds that generator with ``BOOTSTRAP_SEED`` and then
puts its state back: the same runs give the same report, byte for byte.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

BOOTSTRAP_REPS = 1_000
"""Bootstrap resamples of every interval. Three seeds give a task only ten distinct resamples, so more
add nothing there, and the probability of improvement's Mann-Whitney test is slow in each."""
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95
METRICS = ("IQM", "mean", "median")
TAUS = np.linspace(0.0, 1.0, 41)
"""The Re thresholds of the performance profiles."""


@dataclass(frozen=True)
class Estimate:
    """A point estimate and its bootstrap interval."""

    point: float
    low: float
    high: float

    def cell(self, scale: float = 100.0, spec: str = ".1f") -> str:
        """``point [low, high]`` for a markdown table, in percent by default."""
        return f"{scale * self.point:{spec}} [{scale * self.low:{spec}}, {scale * self.high:{spec}}]"


@contextmanager
def _seeded() -> Iterator[None]:
    state = np.random.get_state()  # noqa: NPY002 - rliable samples from the legacy global generator
    np.random.seed(BOOTSTRAP_SEED)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _runs_by_tasks(scores: np.ndarray) -> np.ndarray:
    scores = np.asarray(scores, dtype=float)
    if scores.ndim == 1:
        scores = scores[:, None]
    if scores.ndim != 2 or scores.shape[0] == 0:
        raise ValueError(f"scores must be a (runs x tasks) matrix with at least one run; got shape {scores.shape}.")
    return scores


def aggregates(scores: np.ndarray, names: tuple[str, ...] = METRICS) -> dict[str, Estimate]:
    """The ``names`` of ``METRICS`` (IQM, mean, median) of ``scores`` (runs x tasks; one task: a vector of runs)
    with stratified bootstrap intervals. On one task the mean and median are the mean of its runs; with fewer
    than 4 runs per task the IQM trims nothing either."""
    from rliable import library, metrics

    scores = _runs_by_tasks(scores)
    funcs = {"IQM": metrics.aggregate_iqm, "mean": metrics.aggregate_mean, "median": metrics.aggregate_median}

    def func(s: np.ndarray) -> np.ndarray:
        return np.array([funcs[m](s) for m in names])

    with _seeded():
        point, interval = library.get_interval_estimates(
            {"x": scores}, func, reps=BOOTSTRAP_REPS, confidence_interval_size=CONFIDENCE
        )
    return {
        m: Estimate(float(point["x"][i]), float(interval["x"][0, i]), float(interval["x"][1, i]))
        for i, m in enumerate(names)
    }


def iqm(scores: np.ndarray) -> float:
    """rliable's IQM of ``scores`` (runs x tasks, or a vector of runs), without an interval."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(_runs_by_tasks(scores)))


def improvement(x: np.ndarray, y: np.ndarray) -> tuple[Estimate, list[float]]:
    """P(X > Y): the probability that a run of X beats a run of Y on a task (ties count half), averaged over
    the tasks, with a stratified bootstrap interval (X's and Y's runs resampled independently); and the
    probability on each task."""
    from rliable import library, metrics

    x, y = _runs_by_tasks(x), _runs_by_tasks(y)
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"X and Y need the same tasks; got {x.shape[1]} and {y.shape[1]} task columns.")
    with _seeded():
        point, interval = library.get_interval_estimates(
            {"x": (x, y)}, metrics.probability_of_improvement, reps=BOOTSTRAP_REPS, confidence_interval_size=CONFIDENCE
        )
    per_task = [float(metrics.probability_of_improvement(x[:, [t]], y[:, [t]])) for t in range(x.shape[1])]
    low, high = np.ravel(interval["x"])
    return Estimate(float(point["x"]), float(low), float(high)), per_task


def profile(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The performance profile of ``scores`` at ``TAUS`` (the fraction of runs with Re > tau) and its
    bootstrap band (2 x len(TAUS))."""
    from rliable import library

    with _seeded():
        profiles, bands = library.create_performance_profile(
            {"x": _runs_by_tasks(scores)}, TAUS, reps=BOOTSTRAP_REPS, confidence_interval_size=CONFIDENCE
        )
    return np.asarray(profiles["x"]), np.asarray(bands["x"])


# ---------------------------------------------------------------- pictures


def _pyplot() -> ModuleType:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


Colors = Mapping[str, tuple[float, float, float]]


def palette(names: Sequence[str]) -> dict[str, tuple[float, float, float]]:
    """A colour for each name (seaborn's colour-blind palette, rliable's default): one algorithm, one colour,
    in every plot given the same palette."""
    import seaborn as sns

    return dict(zip(names, sns.color_palette("colorblind", n_colors=len(names)), strict=True))


def plot_intervals(estimates: Mapping[str, Mapping[str, Estimate]], colors: Colors, path: Path, title: str) -> Path:
    """IQM, mean and median of each algorithm with their intervals (rliable's interval plot), in percent."""
    from rliable import plot_utils

    plt = _pyplot()
    names = list(estimates)
    point = {a: np.array([100 * estimates[a][m].point for m in METRICS]) for a in names}
    interval = {
        a: np.array([[100 * getattr(estimates[a][m], k) for m in METRICS] for k in ("low", "high")]) for a in names
    }
    fig, axes = plot_utils.plot_interval_estimates(
        point,
        interval,
        metric_names=list(METRICS),
        algorithms=names,
        colors=colors,
        xlabel=f"Re over training seeds and tasks [%] (bar: {100 * CONFIDENCE:.0f} % stratified bootstrap interval)",
        subfigure_width=4.0,
        row_height=0.55,
        xlabel_y_coordinate=-0.06 - 0.3 / len(names),
    )
    for ax in np.atleast_1d(axes):
        ax.tick_params(labelsize="medium")
        ax.set_xlim(-2, 102)
    fig.suptitle(title, y=1.0, va="bottom", fontsize="x-large")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_profiles(curves: Mapping[str, tuple[np.ndarray, np.ndarray]], colors: Colors, path: Path, title: str) -> Path:
    """Performance profiles: the fraction of runs with Re above each threshold, with bootstrap bands."""
    from rliable import plot_utils

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    plot_utils.plot_performance_profiles(
        {a: c[0] for a, c in curves.items()},
        100 * TAUS,
        performance_profile_cis={a: c[1] for a, c in curves.items()},
        colors=colors,
        ax=ax,
        xlabel=r"Re threshold $\tau$ [%]",
        ylabel=r"fraction of runs with Re $> \tau$",
        labelsize="large",
        ticklabelsize="medium",
    )
    ax.legend(fontsize="medium", loc="best")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_improvement(estimates: Mapping[str, Estimate], reference: str, colors: Colors, path: Path, title: str) -> Path:
    """P(reference > each other algorithm) with its interval (rliable's probability-of-improvement plot)."""
    from rliable import plot_utils

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 1.0 + 0.6 * len(estimates)))
    plot_utils.plot_probability_of_improvement(
        {f"{reference},{b}": e.point for b, e in estimates.items()},
        {f"{reference},{b}": np.array([e.low, e.high]) for b, e in estimates.items()},
        ax=ax,
        colors=[colors[b] for b in estimates],
        xlabel=f"P({reference} > baseline): a run of {reference} beats a run of the baseline on a task",
        left_ylabel=reference,
        right_ylabel="baseline",
        labelsize="medium",
        ticklabelsize="medium",
    )
    ax.set_xlim(0, 1.02)
    ax.axvline(0.5, color="grey", ls="--", lw=1)
    for row, e in enumerate(estimates.values()):  # a bar of no width (every resample alike) still shows its figure
        ax.text(min(e.low, 0.8) - 0.02, row, f"{e.point:.2f} [{e.low:.2f}, {e.high:.2f}]", ha="right", va="center")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
