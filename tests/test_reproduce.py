"""``football-bench reproduce``: statistics over seeds, the smoke budget end to end, resuming, the report."""

from __future__ import annotations

import fcntl
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from football_bench.cli import main
from football_bench.evaluation.report import CEILING_RESULTS
from football_bench.reproduce import (
    ALGORITHMS,
    BEGIN,
    BUDGETS,
    END,
    iqm_interval,
    plan,
    trains_on,
    write_report,
)
from football_bench.tasks import TASKS


def test_iqm_and_bootstrap_over_seeds():
    iqm, lo, hi = iqm_interval(np.array([10.0, 20.0, 30.0, 40.0]))
    assert iqm == 25.0  # the middle half: (20 + 30) / 2
    assert 10.0 <= lo < iqm < hi <= 40.0
    assert iqm_interval(np.array([1.0, 2.0, 6.0]))[0] == 3.0  # 3 seeds: nothing trimmed, the mean
    assert iqm_interval(np.array([5.0, 5.0, 5.0])) == (5.0, 5.0, 5.0)
    assert iqm_interval(np.array([7.0])) == (7.0, 7.0, 7.0)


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
    its config), x 3 seeds, tables and plots."""
    out = tmp_path / "smoke"
    assert main(["reproduce", "--budget", "smoke", "--jobs", "2", "--out", str(out)]) == 0
    report = (out / "results.md").read_text()
    assert "SMOKE BUDGET: these figures are not results" in report
    n_runs = len(plan(BUDGETS["smoke"], ALGORITHMS, tuple(TASKS)))
    assert n_runs == 3 * (7 * len(TASKS) + 1) and f"{n_runs} of {n_runs} runs finished." in report
    for task in TASKS.values():
        section = report.split(f"### {task.id}")[1].split("###")[0]
        for algorithm in ALGORITHMS:
            assert (f"| **{algorithm}** | 3 |" in section) == trains_on(algorithm, task.name), (task.id, algorithm)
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
    stamp = (out / "runs" / "ppo-chip-seed2" / "summary.json").stat().st_mtime_ns
    capsys.readouterr()
    assert main(["reproduce", "--budget", "smoke", "--out", str(out)]) == 0
    assert f"{n_runs} of {n_runs} runs already trained; 0 to go" in capsys.readouterr().out
    assert (out / "runs" / "ppo-chip-seed2" / "summary.json").stat().st_mtime_ns == stamp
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
