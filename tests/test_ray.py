"""``--backend ray`` on a local Ray of two CPUs: the reproduction gives the local report, a killed Ray
worker's run resumes from its checkpoint, and the planner fanned out over Ray acts as in one process."""

from __future__ import annotations

import os
import re
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from football_bench.cli import main
from football_bench.cluster import storage_path
from football_bench.constants import REPO_ROOT
from football_bench.evaluation import task_spec
from football_bench.evaluation.contract import call_act, load_agent
from football_bench.evaluation.fanout import FannedAgent
from football_bench.evaluation.sandbox import resolve_isolation
from football_bench.tasks import get_task
from tests.procs import _cmdline, _pids, _stat

SUBSET = ["--budget", "smoke", "--task", "pass", "--algorithms", "irrl", "ppo", "--seeds", "0"]
"""Two runs: IRRL, which resumes exactly (the killed one), and PPO beside it."""
PLANNER = REPO_ROOT / "agents" / "planner.py"
MEASURED = (10, 11, 12)
"""The report's wall time, CPU time and peak memory columns: measured, never the same twice."""


def test_storage_is_a_folder_every_node_mounts(tmp_path):
    assert storage_path(f"file://{tmp_path}/runs%20here") == tmp_path / "runs here"
    assert storage_path("relative/runs") == Path("relative/runs").absolute()
    with pytest.raises(ValueError, match="mount the s3 bucket"):
        storage_path("s3://bucket/runs")


def test_an_address_needs_the_ray_backend(tmp_path, capsys):
    assert main(["reproduce", "--budget", "smoke", "--out", str(tmp_path), "--address", "auto"]) == 1
    assert main(["evaluate", str(PLANNER), "--task", "pass", "--address", "auto"]) == 1
    assert capsys.readouterr().err.count("--address names a Ray cluster: add --backend ray.") == 2
    assert not any(tmp_path.iterdir())


@pytest.fixture(scope="module")
def local_ray():
    """A local Ray of two CPUs, started by the test; ``--backend ray`` joins it."""
    ray = pytest.importorskip("ray")  # here, not at collection: importing Ray takes seconds
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def local_reproduction(tmp_path_factory) -> Path:
    """The subset reproduced without Ray, its runs on one thread each as a Ray task's (one CPU)."""
    out = tmp_path_factory.mktemp("local")
    assert main(["reproduce", *SUBSET, "--jobs", str(os.cpu_count() or 1), "--out", str(out)]) == 0
    return out


def _unmeasured(report: str, out: Path) -> str:
    """The report without what differs between two identical reproductions: times, memory, the folder."""
    rows = []
    for line in report.replace(str(out), "OUT").splitlines():
        cells = line.split(" | ")
        if line.startswith("| **") and len(cells) == 14:
            for i in MEASURED:
                cells[i] = "measured"
        rows.append(" | ".join(cells))
    return "\n".join(rows)


def _kill_worker_after_first_checkpoint(run_dir: Path, killed: list[int]) -> None:
    """SIGKILL the Ray worker training ``run_dir`` once that run has written its first checkpoint."""
    deadline = time.monotonic() + 240
    while not (run_dir / "checkpoint.pt").is_file() and time.monotonic() < deadline:
        time.sleep(0.1)
    for pid in _pids():
        if f"--out {run_dir} " in _cmdline(pid) and (st := _stat(pid)) is not None:
            worker = int(st[1])
            assert "ray::" in _cmdline(worker) or "default_worker" in _cmdline(worker), _cmdline(worker)
            os.kill(worker, signal.SIGKILL)
            killed.append(worker)
            return


@pytest.mark.slow
def test_ray_reproduction_with_a_killed_worker_gives_the_local_report(local_ray, local_reproduction, tmp_path, capsys):
    """The subset on Ray, its IRRL run's worker SIGKILLed after the first checkpoint: Ray retries the run, it
    resumes from that checkpoint, and the report (tables and learning curves) is the local one, byte for
    byte but for the measured times and memory."""
    out = tmp_path / "ray"
    killed: list[int] = []
    killer = threading.Thread(
        target=_kill_worker_after_first_checkpoint, args=(out / "runs" / "irrl-pass-seed0", killed)
    )
    killer.start()
    assert main(["reproduce", *SUBSET, "--backend", "ray", "--out", str(out)]) == 0
    killer.join()
    log = capsys.readouterr().out
    assert killed, "the IRRL run finished before its worker could be killed"
    assert re.search(r"irrl-pass-seed0: started on .*\n(.*\n)*.*irrl-pass-seed0: resumed on ", log), log
    assert re.search(r"\[2/2\] .*; running 0, queued 0; ETA 0 min", log), log
    expected = (local_reproduction / "results.md").read_text()
    assert "2 of 2 runs finished." in expected
    got = (out / "results.md").read_text()
    assert _unmeasured(got, out) == _unmeasured(expected, local_reproduction)
    for plot in ("reproduce_smoke_pass.png",):
        assert (out / plot).read_bytes() == (local_reproduction / plot).read_bytes()


@pytest.mark.slow
def test_planner_fanned_out_over_ray_acts_as_in_one_process(local_ray):
    """The planner's batches acted on by sandboxed agent processes on two Ray workers: the same actions, hence
    the same per-state outcomes, as the planner's in this one process on the same batches."""
    task = get_task("pass")
    states = task.sample_states(np.random.default_rng(5), 2)
    batches = [states[:1], states[1:]]
    spec = task_spec(task)
    with FannedAgent(PLANNER, spec, workers=2) as fanned:
        assert fanned.isolation == resolve_isolation("auto") and fanned.name == "planner"
        fanned.reset(7)
        spread = np.concatenate(list(fanned.act_batches(batches)))
    planner = load_agent(PLANNER, spec).agent
    alone = np.concatenate([call_act(planner, b, "planner") for b in batches])  # float32, as the sandbox sends
    np.testing.assert_array_equal(spread, alone)
    outcomes = [task.fly(states, a, np.random.default_rng(11), 50)[0] for a in (spread, alone)]
    np.testing.assert_array_equal(outcomes[0].success, outcomes[1].success)
    np.testing.assert_array_equal(outcomes[0].reward, outcomes[1].reward)


@pytest.mark.slow
def test_service_workers_as_ray_tasks_check_their_secrets(local_ray, keys, tmp_path, capsys):
    """``serve worker --backend ray --check``: each of two Ray tasks starts a worker that loads the seed and the
    key against the registry, finds the database migrated, and exits."""
    data = tmp_path / "data"
    assert main(["serve", "create-user", "alice", "--data", str(data)]) == 0  # migrates the database
    worker = ["serve", "worker", "--backend", "ray", "--workers", "2", "--data", str(data), "--check"]
    worker += ["--leaderboard", str(keys.registry), "--hidden-seed-file", str(keys.seed_file), "--allow-unsandboxed"]
    assert main(worker) == 0, (data / "ray-workers.log").read_text()
    assert "2 workers on Ray" in capsys.readouterr().err
