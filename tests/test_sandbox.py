"""The agent process: the same figures as in-process, isolation recorded, interrupts and the pipe
protocol. Hostile agents and files are in test_hostile.py."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from football_bench import leaderboard as lb
from football_bench.cli import main
from football_bench.constants import AGENTS_DIR
from football_bench.evaluation import AgentError, evaluate, load_agent, read_result, task_spec, wire
from football_bench.evaluation.sandbox import AgentProcess, Limits, bubblewrap_available, bwrap_command, evaluate_file
from football_bench.tasks import TASKS, get_task
from tests.procs import _cmdline, alive, descendants

needs_bwrap = pytest.mark.skipif(not bubblewrap_available(), reason="bubblewrap is installed by setup.sh")


@needs_bwrap
@pytest.mark.parametrize("name", sorted(TASKS))
def test_sandboxed_and_in_process_evaluations_agree(name):
    """IRRL's reference agent where the task has one, else the heuristic (both a network-free numpy path
    and torch's are covered by the tasks that have them)."""
    agent_file = AGENTS_DIR / f"irrl_{name}.py"
    agent_file = agent_file if agent_file.is_file() else AGENTS_DIR / "heuristic.py"
    sandboxed = evaluate_file(agent_file, name, isolation="sandbox")
    in_process = evaluate(load_agent(agent_file, task_spec(get_task(name))).agent, name, progress=False)
    assert sandboxed.doc["isolation"] == "sandbox" and in_process.doc["isolation"] == "none"
    assert sandboxed.doc["metrics"] == in_process.doc["metrics"]
    assert sandboxed.doc["per_state"] == in_process.doc["per_state"]
    assert sandboxed.re > 0.2  # an agent that scores, so the comparison is not of two zeros


def test_process_isolation_is_recorded_and_verify_refuses_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(lb, "LEADERBOARD_DIR", tmp_path)
    (tmp_path / "entries").mkdir()
    seed_file = tmp_path / "secrets" / "seed"
    assert main(["leaderboard", "register-seed", "--hidden-seed-file", str(seed_file)]) == 0
    out = tmp_path / "r.json"
    agent = str(AGENTS_DIR / "random.py")
    assert main(["evaluate", agent, "--task", "pass", "--isolation", "process", "--out", str(out), "--quiet"]) == 0
    assert read_result(out)["isolation"] == "process"
    verify = ["leaderboard", "verify", agent, "--task", "pass", "--hidden-seed-file", str(seed_file), "--quiet"]
    assert main([*verify, "--isolation", "process"]) == 1
    assert "needs the sandbox" in capsys.readouterr().err
    assert not any((tmp_path / "entries").iterdir())
    assert main([*verify, "--isolation", "process", "--allow-unsandboxed"]) == 0
    entry = read_result(tmp_path / "entries" / "pass" / "random.verified.json")
    assert entry["isolation"] == "process" and "per_state" not in entry


def test_ctrl_c_stops_the_agent_and_writes_nothing(tmp_path):
    agent = tmp_path / "slow.py"
    agent.write_text(
        "import time\nimport numpy as np\n"
        "class Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs):\n        time.sleep(60)\n        return np.zeros((len(obs), 6))\n"
    )
    out = tmp_path / "r.json"
    cli = Path(sys.executable).with_name("football-bench")
    proc = subprocess.Popen(  # SIGINT as in a terminal, even where the test runner itself ignores it
        [cli, "evaluate", agent, "--task", "pass", "--out", out, "--quiet"],
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and not any("child" in _cmdline(p) for p in descendants(proc.pid)):
        time.sleep(0.2)
    kids = descendants(proc.pid)
    assert kids, "the agent process never started"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and b"no partial result" in err
    assert not out.exists()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(alive(p) for p in kids):
        time.sleep(0.1)
    assert [p for p in kids if alive(p)] == []


def test_an_agent_that_raises_keyboard_interrupt_is_an_error(tmp_path, capsys):
    agent = tmp_path / "interrupt.py"
    agent.write_text(
        "class Agent:\n    def __init__(self, spec): pass\n    def act(self, obs): raise KeyboardInterrupt\n"
    )
    out = tmp_path / "r.json"
    assert main(["evaluate", str(agent), "--task", "pass", "--out", str(out), "--quiet"]) == 1
    assert "`act` raised KeyboardInterrupt" in capsys.readouterr().err and not out.exists()


def test_contract_errors_read_as_in_process(tmp_path):
    agent = tmp_path / "shape.py"
    agent.write_text(
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs): return np.zeros((len(obs), 5))\n"
    )
    with AgentProcess(agent, task_spec(get_task("pass")), where="shape.py") as proc:
        with pytest.raises(AgentError, match=r"^shape\.py: `act` returned shape \(3, 5\) for 3 observations"):
            proc.act(np.zeros((3, 5), dtype=np.float32))
    missing = tmp_path / "import.py"
    missing.write_text("import no_such_module\n")
    with pytest.raises(AgentError, match=r"^import\.py: importing the file raised ModuleNotFoundError"):
        AgentProcess(missing, task_spec(get_task("pass")), where="import.py").start()


def test_limits_are_checked():
    with pytest.raises(ValueError, match="time_limit_s must be a positive number"):
        Limits(time_limit_s=float("nan"))
    with pytest.raises(ValueError, match="memory_limit_mb must be a positive number"):
        Limits(memory_limit_mb=0)


def _pipe_with(data: bytes) -> int:
    r, w = os.pipe()
    os.write(w, data)
    os.close(w)
    return r


def test_wire_round_trip_and_refusals():
    r, w = os.pipe()
    with pytest.raises(wire.WireTimeout):
        wire.receive(r, 1000, time.monotonic() + 0.2)
    wire.send_json(w, {"a": 1})
    wire.send_array(w, np.arange(6.0).reshape(1, 6))
    assert wire.receive(r, 0, time.monotonic() + 5) == {"a": 1}
    np.testing.assert_array_equal(wire.receive(r, 1000, time.monotonic() + 5), np.arange(6.0).reshape(1, 6))
    wire.send_array(w, np.zeros((100, 6)))
    with pytest.raises(wire.WireError, match="at most 1,000 expected"):
        wire.receive(r, 1000, time.monotonic() + 5)
    os.close(w)
    os.close(r)
    for data, match in [
        (b"Z" + (5).to_bytes(8, "little") + b"hello", "unknown kind"),
        (b"J" + (5).to_bytes(8, "little") + b"hello", "not plain JSON"),
        (b"J" + (2).to_bytes(8, "little") + b"[]", "not a JSON object"),
        (b"A" + (5).to_bytes(8, "little") + b"hello", "not a plain .npy array"),
        (b"J" + (10).to_bytes(8, "little") + b"{}", "closed its pipe"),
    ]:
        fd = _pipe_with(data)
        with pytest.raises(wire.WireError, match=match):
            wire.receive(fd, 1000, time.monotonic() + 5)
        os.close(fd)


def test_object_arrays_never_cross_the_pipe():
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    payload = buf.getvalue()
    fd = _pipe_with(b"A" + len(payload).to_bytes(8, "little") + payload)
    with pytest.raises(wire.WireError, match="of dtype object, not a plain number type"):
        wire.receive(fd, 10_000, time.monotonic() + 5)
    os.close(fd)


def test_masks_cover_secrets_beside_the_agent_but_not_its_own_folder(tmp_path):
    agent_dir = tmp_path / "results" / "run"
    agent_dir.mkdir(parents=True)
    seed_file = agent_dir / "seed"
    seed_file.write_text("1")
    (tmp_path / "results" / "leaderboard").mkdir()
    secrets = [tmp_path / "results", seed_file, tmp_path / "results" / "leaderboard"]
    cmd = bwrap_command(agent_dir, secrets, Limits(), {})
    masked = {cmd[i + 1] for i, a in enumerate(cmd) if a == "--tmpfs"} | {
        cmd[i + 2] for i, a in enumerate(cmd) if a == "--ro-bind" and cmd[i + 1] == "/dev/null"
    }
    assert str(seed_file) in masked  # a secret inside the agent's folder is masked
    assert str(tmp_path / "results") not in masked  # the folder holding the agent is not
    assert str(tmp_path / "results" / "leaderboard") not in masked  # not bound, so nothing to mask
