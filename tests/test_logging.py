"""What a training run tells while and after it trains: TensorBoard's event files (read back as TensorBoard reads
them), Weights & Biases (offline: nothing leaves the machine), the progress bar's postfix and the summary table.
The TensorBoard files of IRRL's and the SB3 baselines' runs are checked by their run tests too."""

from __future__ import annotations

import re
import sys

import pytest

from football_bench.algorithms.baselines import train_baseline
from football_bench.algorithms.train import Curve, TensorBoardLog, format_summary, train_irrl
from football_bench.cli import main
from tests.events import scalars
from tests.test_baselines import tiny
from tests.test_irrl import tiny_pass_config


def test_a_curve_logs_its_points_shows_them_and_sums_them_up(tmp_path):
    curve = Curve(tmp_path, "a run", [], 0.0, [TensorBoardLog(tmp_path)])
    curve.record(0, (0.25, 0.5), {})
    curve.record(100, (0.5, 0.75), {"critic_loss": 0.125, "train_success": 0.5})
    assert curve.postfix(noise="0.1") == {"val_Re": "50.0%", "val_reward": "0.750", "noise": "0.1"}
    summary = curve.summary(algorithm="irrl", target_networks=False, seed=3, network_params=12_345, extra="kept")
    logged = scalars(tmp_path / "tensorboard")
    assert logged["validation/Re"] == [(0, 0.25), (100, 0.5)] and logged["train/critic_loss"] == [(100, 0.125)]
    table = format_summary(summary).splitlines()
    rows = dict(re.split(r"\s{2,}", line, maxsplit=1) for line in table)
    assert next(iter(rows)) == "algorithm" and list(rows)[-1] == "extra" and rows["extra"] == "kept"
    assert rows["training states"] == "100" and rows["network parameters"] == "12,345"
    assert rows["final validation Re"] == "50.0 %" and rows["target networks"] == "no"
    assert rows["to 90 % of the final Re"].startswith("100 states, ") and rows["wall time"].endswith(" s")


def test_wandb_asked_but_not_installed_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "wandb", None)  # what `import wandb` meets where it is not installed
    run = tmp_path / "run"
    assert main(["train", "irrl", "--task", "pass", "--wandb", "--out", str(run), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "--wandb needs Weights & Biases, which is not installed: pip install" in err and "Traceback" not in err
    assert not run.exists()


@pytest.mark.slow
def test_wandb_offline_runs_hold_the_scalars_and_resume(tmp_path, monkeypatch):
    wandb = pytest.importorskip("wandb")
    for name in ("WANDB_CACHE_DIR", "WANDB_CONFIG_DIR", "WANDB_DATA_DIR"):
        monkeypatch.setenv(name, str(tmp_path / name.lower()))
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    run = tmp_path / "run"
    train_irrl(tiny_pass_config(total_samples=512), run, progress=False, wandb=True)
    train_irrl(tiny_pass_config(total_samples=1024), run, resume=True, progress=False, wandb=True)
    baseline = tmp_path / "ppo"
    train_baseline(tiny("ppo"), baseline, progress=False, wandb=True)
    wandb.teardown()  # a finished run's records reach its file a moment later; at exit, or now
    run_id = (run / "wandb-id").read_text().strip()
    sessions = sorted((run / "wandb").glob("offline-run-*"))
    assert len(sessions) == 2 and all(s.name.endswith(f"-{run_id}") for s in sessions)  # one W&B run, resumed
    for session in sessions:
        (records,) = session.glob("run-*.wandb")
        data = records.read_bytes()
        assert b"validation/Re" in data and b"validation/mean_reward" in data
    assert scalars(run / "tensorboard")["validation/Re"][-1][0] == 1024  # TensorBoard's files beside
    (session,) = (baseline / "wandb").glob("offline-run-*/run-*.wandb")
    assert b"validation/Re" in session.read_bytes()
