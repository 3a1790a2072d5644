"""``football-bench reproduce``: statistics over seeds, the smoke budget end to end, resuming, the report."""

from __future__ import annotations

import fcntl
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from scipy import stats

from football_bench import over_seeds
from football_bench.cli import main
from football_bench.evaluation.report import CEILING_RESULTS
from football_bench.reproduce import (
    ALGORITHMS,
    BEGIN,
    BUDGETS,
    END,
    plan,
    trains_on,
    write_report,
)
from football_bench.tasks import TASKS


@pytest.fixture
def few_resamples(monkeypatch):
    """The statistics' behaviour, not their precision: 200 bootstrap resamples keep these tests fast."""
    monkeypatch.setattr(over_seeds, "BOOTSTRAP_REPS", 200)


@pytest.mark.usefixtures("few_resamples")
def test_iqm_mean_and_median_with_stratified_intervals():
    seeds = over_seeds.aggregates(np.array([0.1, 0.2, 0.3, 0.4]))
    assert seeds["IQM"].point == pytest.approx(0.25)  # the middle half: (0.2 + 0.3) / 2
    assert 0.1 <= seeds["IQM"].low < 0.25 < seeds["IQM"].high <= 0.4
    three = over_seeds.aggregates(np.array([0.1, 0.2, 0.6]))
    assert three["IQM"].point == pytest.approx(0.3) == three["mean"].point == three["median"].point  # the mean
    # three seeds: three draws of the lowest have probability 1/27 > 2.5 %, so the interval spans the seeds
    assert (three["IQM"].low, three["IQM"].high) == pytest.approx((0.1, 0.6))
    assert over_seeds.aggregates(np.full(3, 0.5))["IQM"] == over_seeds.Estimate(0.5, 0.5, 0.5)
    # over tasks: the IQM pools every run; the mean and median are those of the per-task means
    runs = np.array([[0.9, 0.2, 0.5], [0.8, 0.3, 0.1], [1.0, 0.1, 0.3]])
    state = np.random.get_state()  # noqa: NPY002
    tasks = over_seeds.aggregates(runs)
    assert tasks["IQM"].point == pytest.approx(stats.trim_mean(runs.ravel(), 0.25))
    assert tasks["mean"].point == pytest.approx(0.4667, abs=1e-4) and tasks["median"].point == pytest.approx(0.3)
    assert all(e.low <= e.point <= e.high for e in tasks.values())
    assert over_seeds.aggregates(runs) == tasks  # seeded: the same runs, the same intervals
    assert all(np.array_equal(a, b) for a, b in zip(np.random.get_state(), state, strict=True))  # noqa: NPY002
    with pytest.raises(ValueError, match="at least one run"):
        over_seeds.aggregates(np.zeros((0, 2)))


@pytest.mark.usefixtures("few_resamples")
def test_probability_of_improvement_and_performance_profile():
    better, worse = np.array([[0.9, 0.8], [0.95, 0.7]]), np.array([[0.5, 0.75], [0.6, 0.6]])
    estimate, per_task = over_seeds.improvement(better, worse)
    assert per_task == [1.0, 0.75] and estimate.point == pytest.approx(0.875)  # 3 of 4 pairs on task 2
    assert estimate.low <= 0.875 <= estimate.high <= 1.0
    assert over_seeds.improvement(worse, worse)[0].point == 0.5
    with pytest.raises(ValueError, match="same tasks"):
        over_seeds.improvement(better, worse[:, :1])
    curve, band = over_seeds.profile(better)
    assert curve.shape == over_seeds.TAUS.shape and band.shape == (2, len(over_seeds.TAUS))
    assert curve[0] == 1.0 and curve[-1] == 0.0 and np.all(np.diff(curve) <= 0)
    assert curve[over_seeds.TAUS.searchsorted(0.75)] == 0.75  # 3 of the 4 runs above 0.75


def test_report_replaces_only_its_block(tmp_path):
    doc = tmp_path / "results.md"
    doc.write_text(f"# Results\n\nhand-written\n\n{BEGIN}\nold\n{END}\n\n## Discussion\nkept\n")
    write_report(f"{BEGIN}\nnew\n{END}\n", doc)
    assert doc.read_text() == f"# Results\n\nhand-written\n\n{BEGIN}\nnew\n{END}\n\n## Discussion\nkept\n"


@pytest.mark.slow
def test_two_run_reproduction_resumes_and_reports(tmp_path, capsys):
    """``reproduce`` end to end on two runs: one trained, then the same folder given a second seed trains only
    that (the first kept), evaluates both and reports them; a second reproduction there is refused while one
    trains."""
    out = tmp_path / "two"
    args = ["reproduce", "--budget", "smoke", "--task", "pass", "--algorithms", "ppo", "--out", str(out), "--seeds"]
    assert main([*args, "0"]) == 0
    first = out / "runs" / "ppo-pass-seed0"
    stamp = (first / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main([*args, "0", "1"]) == 0
    assert "1 of 2 runs already trained; 1 to go" in capsys.readouterr().out
    assert (first / "summary.json").stat().st_mtime_ns == stamp
    report = (out / "results.md").read_text()
    assert "SMOKE BUDGET: these figures are not results" in report and "2 of 2 runs finished." in report
    section = report.split("### Pass-v0")[1]
    assert "| **ppo** | 2 |" in section and "| **irrl**" not in section and "### Chip-v0" not in report
    assert "paper: ppo" in section and "model-based ceiling" in section
    image = iio.imread(out / "reproduce_smoke_pass.png")
    assert image.shape[0] > 300 and image.std() > 0
    for run in ("ppo-pass-seed0", "ppo-pass-seed1"):
        assert '"cpu_time_s"' in (out / "runs" / run / "resources.json").read_text()
        assert (out / "runs" / run / "result.json").is_file()
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        assert main([*args, "0"]) == 1
        assert "another `reproduce` is training" in capsys.readouterr().err
        assert main([*args, "0", "--report-only"]) == 0


@pytest.mark.slow
def test_smoke_reproduction_end_to_end(tmp_path, capsys):
    """The CI run of ``reproduce --budget smoke``: every algorithm on every task (irrl-scratch where the task has
    its config), x the smoke budget's seeds, tables and plots."""
    out = tmp_path / "smoke"
    assert main(["reproduce", "--budget", "smoke", "--jobs", "2", "--out", str(out)]) == 0
    report = (out / "results.md").read_text()
    assert "SMOKE BUDGET: these figures are not results" in report
    seeds = len(BUDGETS["smoke"].seeds)
    n_runs = len(plan(BUDGETS["smoke"], ALGORITHMS, tuple(TASKS)))
    assert n_runs == seeds * (7 * len(TASKS) + 1) and f"{n_runs} of {n_runs} runs finished." in report
    for task in TASKS.values():
        section = report.split(f"### {task.id}")[1].split("###")[0]
        for algorithm in ALGORITHMS:
            trained = trains_on(algorithm, task.name)
            assert (f"| **{algorithm}** | {seeds} |" in section) == trained, (task.id, algorithm)
        assert ("paper: irrl" in section) == (task.paper is not None)
        ceiling = Path(str(CEILING_RESULTS).format(task=task.name)).is_file()
        assert ("model-based ceiling" in section) == ceiling
        assert ("The paper has no figures for this task." in section) == (task.paper is None)
        image = iio.imread(out / f"reproduce_smoke_{task.name}.png")
        assert image.shape[0] > 300 and image.std() > 0
    for run in out.glob("runs/*"):
        resources = (run / "resources.json").read_text()
        assert '"cpu_time_s"' in resources and (run / "result.json").is_file()
    # again: everything is kept, nothing is trained twice, the report is the same
    stamp = (out / "runs" / "ppo-chip-seed1" / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["reproduce", "--budget", "smoke", "--out", str(out)]) == 0
    assert f"{n_runs} of {n_runs} runs already trained; 0 to go" in capsys.readouterr().out
    assert (out / "runs" / "ppo-chip-seed1" / "summary.json").stat().st_mtime_ns == stamp
    assert (out / "results.md").read_text() == report
    # a second reproduction into the same folder is refused while one trains there
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        assert main(["reproduce", "--budget", "smoke", "--out", str(out)]) == 1
        assert "another `reproduce` is training" in capsys.readouterr().err
        assert main(["reproduce", "--budget", "smoke", "--out", str(out), "--report-only"]) == 0


def test_reproduce_bad_arguments(capsys):
    with pytest.raises(SystemExit):
        main(["reproduce", "--budget", "huge"])
    assert main(["reproduce", "--budget", "smoke", "--jobs", "0"]) == 2
    assert "--jobs must be at least 1" in capsys.readouterr().err
