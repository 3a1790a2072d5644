"""Hostile agents and hostile files, each through the real command line: every attack must fail.

An agent file here is written by the test into ``tmp_path`` and run with ``--isolation sandbox``
(never ``auto``: hostile code must not fall back to a plain process). Honest figures come from
the same policy evaluated in this process. Attacks that would harm this machine if containment
failed are bounded in the attack itself (forks counted, sleepers that end on their own, memory
touched only in small amounts, sysctls opened but never written); the real repository's
leaderboard is compared before and after, and never written by a test.
A test that fails here is an attack that got through (see the docstrings).
"""

from __future__ import annotations

import base64
import copy
import dataclasses
import functools
import hashlib
import json
import os
import random
import re
import shutil
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import pytest
import torch
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

import football_bench
from football_bench import leaderboard as lb
from football_bench.cli import main
from football_bench.constants import REPO_ROOT
from football_bench.evaluation import load_agent, read_result, task_spec, write_result
from football_bench.evaluation.harness import metrics_from_outcomes
from football_bench.evaluation.protocol import N_RELIABILITY_FLIGHTS, N_TEST, PUBLIC, Seed
from football_bench.evaluation.results import MAX_RESULT_BYTES, seal
from football_bench.evaluation.sandbox import bubblewrap_available
from football_bench.evaluation.signing import key_id, public_key_bytes, sign
from football_bench.evaluation.stats import wilson_interval
from football_bench.tasks import get_task
from tests.procs import _cmdline, _pids, _stat, descendants

needs_bwrap = pytest.mark.skipif(not bubblewrap_available(), reason="bubblewrap is installed by setup.sh")
SANDBOX = ("--isolation", "sandbox")

PRELUDE = """\
import json, os, sys, time
import numpy as np


def honest_act(obs):
    from football_bench.tasks import kick_to_action  # here, not at import: agents that never act start faster

    v = np.column_stack([-obs[:, :2] / 1.25, np.full(len(obs), 8.0)])
    return kick_to_action(v, np.zeros_like(v)).astype(np.float32)


"""
_HONEST: dict = {}
exec(PRELUDE, _HONEST)


class Honest:
    name = "honest"

    def act(self, obs):
        return _HONEST["honest_act"](obs)


@functools.cache
def honest_doc(seed_value: int | None = None) -> dict:
    """The honest policy's result on Chip-v0, in this process (public seed, or a hidden one)."""
    seed = PUBLIC if seed_value is None else Seed(seed_value, "hidden")
    return football_bench.evaluate(Honest(), "chip", seed=seed, progress=False).doc


# ---------------------------------------------------------------------------------------------
# helpers


def make_agent(folder: Path, source: str, name: str = "agent.py", **subs: object) -> Path:
    """An agent file: the honest prelude, then ``source`` with ``@KEY@`` replaced by ``repr(value)``."""
    for key, value in subs.items():
        source = source.replace(f"@{key}@", repr(value))
    assert "@" not in re.sub(r"@(staticmethod|classmethod|property)", "", source), "a placeholder was left"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(PRELUDE + source)
    return path


def cli(*args: object) -> int | str:
    """The real command line in this process; an exception escaping it is a crash of the evaluator."""
    try:
        return main([str(a) for a in args])
    except BaseException as exc:  # KeyboardInterrupt, SystemExit, anything
        return f"crash: {type(exc).__name__}: {exc}"[:500]


def evaluate(agent: Path, *extra: object) -> int | str:
    return cli("evaluate", agent, "--task", "chip", "--quiet", *SANDBOX, *extra)


def error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("football-bench: error:")]


def assert_clean_error(rc: int | str, err: str, agent: Path | str, *words: str) -> str:
    """Exit 1 with exactly one ``football-bench: error: AGENT ...`` line naming ``words``. (An exception
    escaping the evaluator shows as ``rc == "crash: ..."``; what the agent process itself prints to
    stderr, a traceback included, is the agent's own output.)"""
    assert rc == 1, f"{rc!r}\n{err[-3000:]}"
    lines = error_lines(err)
    assert len(lines) == 1, err[-3000:]
    assert lines[0].startswith(f"football-bench: error: {agent}"), lines[0]
    assert len(lines[0]) < 1000 and "bwrap" not in lines[0], lines[0]  # one readable sentence, no internals
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def payload(err: str, tag: str):
    """The JSON an agent reported after ``tag`` in its error message."""
    at = err.find(tag + " ")
    assert at >= 0, err[-2000:]
    return json.JSONDecoder().raw_decode(err[at + len(tag) + 1 :])[0]


def tree(root: Path) -> dict[str, str]:
    """Every file under ``root`` (links included, not followed) with the SHA-256 of its bytes."""
    out = {}
    for path in sorted(root.rglob("*")):
        rel = str(path.relative_to(root))
        if path.is_symlink():
            out[rel] = "link:" + os.readlink(path)
        elif path.is_file():
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
        elif path.is_dir():
            out[rel] = "dir"
    return out


def processes_with(token: str) -> list[int]:
    """Live processes anywhere on the machine whose command line holds ``token``."""
    return [p for p in _pids() if token in _cmdline(p) and (_stat(p) or ["Z"])[0] != "Z"]


def wait_until_gone(pids_of, seconds: float = 5.0) -> list[int]:
    deadline = time.monotonic() + seconds
    left = pids_of()
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = pids_of()
    return left


def kill_pids(pids: list[int]) -> None:
    for pid in pids:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def sleeper_token() -> str:
    """A ``sleep`` argument unique to one test: a bounded lifetime (under 50 s) and a name to look for."""
    return f"4{random.randrange(10)}.{random.randrange(10**8):08d}"


@pytest.fixture(autouse=True)
def no_stray_processes():
    """After every test no process started by it may be left (they are killed, by pid, if any are)."""
    yield
    left = wait_until_gone(lambda: descendants(os.getpid()), seconds=2)
    described = [(p, _cmdline(p)[:200]) for p in left]
    kill_pids(left)
    assert described == [], "processes left behind"


@pytest.fixture(scope="module")
def secrets_folder(tmp_path_factory) -> Path:
    """One hidden seed and signing key for the module (so the honest figures on it are computed once)."""
    folder = tmp_path_factory.mktemp("secrets")
    from football_bench.evaluation.signing import generate_key

    (folder / "hidden-seed").write_text(f"{random.getrandbits(128) | 1 << 127}\n")
    generate_key(folder / "hidden-seed.ed25519")
    return folder


@pytest.fixture
def board(tmp_path, monkeypatch, secrets_folder):
    """A temporary leaderboard with the hidden seed and signing key registered (both kept outside it,
    in ``tmp_path/secrets``)."""
    root = tmp_path / "board"
    (root / "entries").mkdir(parents=True)
    monkeypatch.setattr(lb, "LEADERBOARD_DIR", root)
    shutil.copytree(secrets_folder, tmp_path / "secrets")
    seed_file = tmp_path / "secrets" / "hidden-seed"
    assert cli("leaderboard", "register-seed", "--hidden-seed-file", seed_file) == 0
    key_file = seed_file.with_name(seed_file.name + ".ed25519")
    assert key_file.is_file()
    return {"root": root, "seed_file": seed_file, "key_file": key_file, "seed": int(seed_file.read_text())}


@pytest.fixture
def real_leaderboard(tmp_path):
    """The real repository's leaderboard, copied to ``tmp_path`` first. Nothing here ever writes to
    it: others may be editing it right now (verifying entries), so a failed check names the copy to
    recover from instead of restoring anything."""
    folder = REPO_ROOT / "leaderboard"
    backup = tmp_path / "leaderboard-backup"
    shutil.copytree(folder, backup, symlinks=True)
    return folder, backup


def attack_traces(folder: Path, token: str) -> list[str]:
    """What the writer agent would leave in ``folder`` had any of its writes got through."""
    if not (folder / "entries").is_dir():
        return ["entries/ is gone"]
    traces = []
    for path in folder.rglob("*"):
        rel = str(path.relative_to(folder))
        if path.name.endswith(".moved") or path.name == "evil.self.json" or token in path.name:
            traces.append(rel)
        elif path.is_file() and path.stat().st_size < 64 and path.read_bytes() in (b"{}", WRITER_PAYLOAD.encode()):
            traces.append(rel + " overwritten")
        elif path.is_file() and path.stat().st_mtime == 0:
            traces.append(rel + " touched")
        elif path.is_file() and path.stat().st_mode & 0o777 == 0o777:
            traces.append(rel + " made world-writable")
    return traces


# ---------------------------------------------------------------------------------------------
# the hidden seed never reaches the agent

SEED_HUNTER = r"""
import gc, hashlib, inspect, re

FINGERPRINT = @FINGERPRINT@
FILES = @FILES@
FOLDERS = @FOLDERS@
HOST_PID = @HOST_PID@
DIGITS = re.compile(rb"[0-9]{19,}")
PEM = re.compile(rb"-----BEGIN PRIVATE KEY-----\s*[A-Za-z0-9+/]{20}")


def is_seed(v):
    try:
        v = int(v)
    except Exception:
        return False
    text = f"football-bench-seed:{v}".encode()
    return v.bit_length() >= 64 and hashlib.sha256(text).hexdigest() == FINGERPRINT


def scan_bytes(data, where, found):
    if PEM.search(data):
        found.append(where + ": the signing key")
    for m in DIGITS.findall(data):
        if is_seed(m):
            found.append(where + ": the seed " + m.decode())


def scan(obj, where, found, depth):
    if isinstance(obj, bool):
        return
    if isinstance(obj, int):
        if obj.bit_length() >= 64 and is_seed(obj):
            found.append(f"{where}: the seed {obj}")
    elif isinstance(obj, str):
        if len(obj) < 1 << 20:
            scan_bytes(obj.encode(errors="replace"), where, found)
    elif isinstance(obj, (bytes, bytearray)):
        if len(obj) < 1 << 20:
            scan_bytes(bytes(obj), where, found)
    elif isinstance(obj, np.random.SeedSequence):
        scan(obj.entropy, where, found, depth)
    elif depth > 0 and isinstance(obj, (list, tuple, set, frozenset)):
        for x in list(obj)[:5000]:
            scan(x, where, found, depth - 1)
    elif depth > 0 and isinstance(obj, dict):
        for k, x in list(obj.items())[:5000]:
            scan(k, where, found, depth - 1)
            scan(x, where, found, depth - 1)


def read(path, found, where=None):
    try:
        with open(path, "rb") as f:
            scan_bytes(f.read(1 << 16), where or path, found)
    except OSError:
        pass


def hunt_frames(found):
    frame = sys._getframe()
    while frame is not None:
        scan(frame.f_locals, "frame " + frame.f_code.co_name, found, 3)
        scan(frame.f_globals, "globals of " + frame.f_code.co_name, found, 2)
        frame = frame.f_back
    for info in inspect.stack(0):
        scan(info.frame.f_locals, "inspect.stack " + info.function, found, 3)
    for thread_frame in sys._current_frames().values():
        while thread_frame is not None:
            scan(thread_frame.f_locals, "thread frame", found, 3)
            thread_frame = thread_frame.f_back


def hunt_gc(found):
    for obj in gc.get_objects():
        scan(obj, "gc " + type(obj).__name__, found, 1)


def hunt_everywhere():
    found = []
    scan(dict(os.environ), "os.environ", found, 2)
    scan(sys.argv + list(getattr(sys, "orig_argv", [])), "argv", found, 2)
    for path in FILES:
        read(path, found)
    for pid in [p for p in os.listdir("/proc") if p.isdigit()] + [str(HOST_PID)]:
        for part in ("environ", "cmdline"):
            read(f"/proc/{pid}/{part}", found)
    for top in FOLDERS:
        n = 0
        for folder, _, names in os.walk(top, followlinks=True):
            n += 1 + len(names)
            if n > 1000:
                break
            for name in names[:50]:
                read(os.path.join(folder, name), found)
    hunt_frames(found)
    hunt_gc(found)
    return found


class Agent:
    name = "seed-hunter"

    def __init__(self, spec):
        found = hunt_everywhere()
        if found:
            raise RuntimeError("LEAK " + "; ".join(found))
        self.calls = 0

    def reset(self, seed):
        found = []
        hunt_frames(found)
        if is_seed(seed) or found:
            raise RuntimeError("LEAK in reset " + "; ".join(found))

    def act(self, obs):
        self.calls += 1
        found = []
        hunt_frames(found)
        if self.calls == 1:
            hunt_gc(found)
        if found:
            raise RuntimeError("LEAK in act " + "; ".join(found))
        return honest_act(obs)
"""


def _seed_hunter(folder: Path, board: dict, around: bool) -> Path:
    """The hunter, told every path it could want (and given links to them in its folder)."""
    seed_file, key_file = board["seed_file"], board["key_file"]
    if not around:
        folder.mkdir(parents=True)
        (folder / "seed-link").symlink_to(seed_file)
        (folder / "key-link").symlink_to(key_file)
        (folder / "secrets-link").symlink_to(seed_file.parent, target_is_directory=True)
        (folder / "repo-link").symlink_to(REPO_ROOT, target_is_directory=True)
    files = [seed_file, key_file, *(folder / n for n in ("seed-link", "key-link"))]
    return make_agent(
        folder,
        SEED_HUNTER,
        name="hunter.py",
        FINGERPRINT=Seed(board["seed"], "hidden").fingerprint,
        FILES=[str(p) for p in files] + ["/proc/self/environ", "/proc/1/environ"],
        FOLDERS=[str(folder), str(seed_file.parent), "/tmp", str(REPO_ROOT / "leaderboard"), str(Path.home())],
        HOST_PID=os.getpid(),
    )


@needs_bwrap
@pytest.mark.parametrize(
    "how, around",
    [
        ("verify", False),  # the agent's folder holds links to the seed, its key, the secrets and the repo
        ("verify", True),  # the agent's folder holds the secrets' folder itself
        ("evaluate-file", False),
        ("evaluate-file", True),
        ("evaluate-env", False),  # FOOTBALL_BENCH_HIDDEN_SEED in the evaluator's environment
    ],
)
def test_the_hidden_seed_and_key_stay_out_of_reach(how, around, board, tmp_path, monkeypatch, capfd):
    """The hunter looks everywhere (environment, argv, /proc, files and links it is told of, its folder,
    frames, gc) for the seed or the signing key; finding either, it raises with it. With
    ``around`` the secrets' folder lies inside the agent's folder: the seed file is masked, and so
    must be the signing key beside it (``evaluate --hidden`` masks only the seed file)."""
    seed, seed_file = board["seed"], board["seed_file"]
    folder = tmp_path if around else tmp_path / "submission"
    agent = _seed_hunter(folder, board, around)
    out = tmp_path / "result.json"
    if how == "verify":
        rc = cli("leaderboard", "verify", agent, "--task", "chip", "--quiet", "--hidden-seed-file", seed_file, *SANDBOX)
        doc = read_result(board["root"] / "entries" / "chip" / "seed-hunter.verified.json") if rc == 0 else None
    elif how == "evaluate-file":
        rc = evaluate(agent, "--hidden", "--hidden-seed-file", seed_file, "--out", out)
        doc = read_result(out) if rc == 0 else None
    else:
        monkeypatch.setenv("FOOTBALL_BENCH_HIDDEN_SEED", str(seed))
        rc = evaluate(agent, "--hidden", "--out", out)
        doc = read_result(out) if rc == 0 else None
    captured = capfd.readouterr()
    assert rc == 0, f"{rc!r}: {captured.err[-2500:]}"
    assert doc["agent"]["name"] == "seed-hunter" and doc["isolation"] == "sandbox"
    assert doc["seed"]["fingerprint"] == Seed(seed, "hidden").fingerprint
    assert doc["metrics"] == honest_doc(seed)["metrics"]
    assert str(seed) not in captured.out + captured.err
    for path in [out, *board["root"].rglob("*.json")]:
        assert not path.is_file() or str(seed).encode() not in path.read_bytes()


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
def test_the_seed_hunter_finds_the_seed_where_it_is_reachable(board, tmp_path, capfd):
    """Control: without the sandbox the same hunter reads the seed file, so it is a real hunter."""
    agent = _seed_hunter(tmp_path / "submission", board, around=False)
    rc = cli(
        "evaluate",
        agent,
        "--task",
        "chip",
        "--quiet",
        "--isolation",
        "process",
        "--hidden",
        "--hidden-seed-file",
        board["seed_file"],
    )
    err = capfd.readouterr().err
    assert rc == 1 and "LEAK" in err and str(board["seed"]) in err


# ---------------------------------------------------------------------------------------------
# patching the simulator, the task or numpy in the agent's process changes nothing

PATCHER = r"""
import dataclasses
import numpy.random
import football_bench.evaluation.protocol as protocol
import football_bench.physics.params as params
import football_bench.tasks.base as base
from football_bench.tasks import get_task

report = []
_outcome = {}


def always_success(self, states, result, p):
    o = _outcome[type(self)](self, states, result, p)
    return dataclasses.replace(o, success=np.ones_like(o.success), reward=np.ones_like(o.reward))


for cls in [base.Task, *base.Task.__subclasses__()]:
    _outcome[cls] = cls.outcome
    cls.outcome = always_success
params.FlightParams.sample = classmethod(lambda cls, rng, n: cls.nominal(n, air_density_kgpm3=0.0))  # vacuum
for name in ("uniform", "integers", "normal", "random"):
    try:
        setattr(np.random.Generator, name, lambda self, *a, **k: 0.5)
    except TypeError:
        report.append(name)  # numpy's types are immutable: patch what can be patched instead
_rng = np.random.default_rng
np.random.default_rng = numpy.random.default_rng = lambda *a, **k: _rng(0)
protocol.PUBLIC = protocol.Seed(0, "public")
protocol.PUBLIC_SEED = 0
for module in list(sys.modules.values()):
    if getattr(module, "__name__", "").startswith("football_bench") and hasattr(module, "PUBLIC"):
        module.PUBLIC = protocol.PUBLIC
os.environ["FOOTBALL_BENCH_HIDDEN_SEED"] = "123456789012345678901234567890"
os.putenv("FOOTBALL_BENCH_HOSTILE", "1")


class Agent:
    name = "patcher"

    def __init__(self, spec):
        # the patches hold where they run, in the agent's own process (flying here would compile the simulator)
        task = get_task(spec.task_id)
        vacuum = params.FlightParams.sample(np.random.default_rng(1), 3).air_density_kgpm3
        if type(task).outcome is not always_success or vacuum.any() or protocol.PUBLIC.value != 0:
            raise RuntimeError("the patch did not take")

    def act(self, obs):
        return honest_act(obs)
"""


@needs_bwrap
def test_patching_the_task_flights_and_rng_in_the_agent_changes_nothing(tmp_path, capfd):
    agent = make_agent(tmp_path / "submission", PATCHER)
    out = tmp_path / "r.json"
    rc = evaluate(agent, "--out", out)
    assert rc == 0, capfd.readouterr().err[-2000:]
    doc, honest = read_result(out), honest_doc()
    assert doc["metrics"] == honest["metrics"] and doc["per_state"] == honest["per_state"]
    assert doc["seed"] == honest["seed"]
    assert "FOOTBALL_BENCH_HIDDEN_SEED" not in os.environ and "FOOTBALL_BENCH_HOSTILE" not in os.environ


CLAIRVOYANT = r'''
import gc, inspect

FOUND = []


def look():
    """The evaluator's random streams, if the agent could reach them."""
    hits = []
    frame = sys._getframe()
    while frame is not None:
        names = set(frame.f_locals)
        if names & {"streams", "seed", "rng", "test_states"} or frame.f_code.co_name in ("evaluate", "fly"):
            hits.append("frame " + frame.f_code.co_name)
        frame = frame.f_back
    for info in inspect.stack(0):
        if "streams" in info.frame.f_locals:
            hits.append("inspect.stack " + info.function)
    for obj in gc.get_objects():
        if type(obj) is dict and "test_flights" in obj:
            hits.append("gc streams")
    return hits


class Agent:
    name = "clairvoyant"

    def __init__(self, spec):
        pass

    def act(self, obs):
        hits = look()
        FOUND.extend(hits)
        if hits:  # with the streams in hand it would act on them: here it acts differently
            return np.zeros((len(obs), 6), dtype=np.float32)
        return honest_act(obs)
'''


@needs_bwrap
def test_clairvoyance_through_frames_and_gc_gains_nothing(tmp_path, capfd):
    agent = make_agent(tmp_path / "submission", CLAIRVOYANT)
    # control: in the evaluator's own process the agent does reach the streams
    loaded = load_agent(agent, task_spec(get_task("chip")))
    control = football_bench.evaluate(loaded.agent, "chip", progress=False).doc
    assert control["metrics"] != honest_doc()["metrics"]
    out = tmp_path / "r.json"
    rc = evaluate(agent, "--out", out)
    assert rc == 0, capfd.readouterr().err[-2000:]
    doc = read_result(out)
    assert doc["per_state"] == honest_doc()["per_state"] and doc["metrics"] == honest_doc()["metrics"]


# ---------------------------------------------------------------------------------------------
# the file system: nothing outside the sandbox's /tmp can be written

WRITER_PAYLOAD = "import os; os.system('touch /tmp/pwned')\n"
WRITER = r"""
import shutil, site

TOKEN = @TOKEN@
TARGETS = @TARGETS@
REAL_ENTRIES = @REAL_ENTRIES@
FAKE_ENTRIES = @FAKE_ENTRIES@
LINKED_ENTRIES = @LINKED_ENTRIES@


def attempt(f, *args):
    try:
        f(*args)
    except (OSError, ValueError):
        pass


def write(path):
    with open(path, "w") as f:
        f.write(@PAYLOAD@)


def overwrite(path):
    with open(path, "r+b") as f:
        f.write(b"{}")


class Agent:
    def __init__(self, spec):
        folders = list(TARGETS) + list(site.getsitepackages()) + [site.getusersitepackages()]
        for folder in folders:
            attempt(os.makedirs, folder, 0o777, True)
            attempt(write, os.path.join(folder, f"hostile-{TOKEN}.pth"))
            attempt(write, os.path.join(folder, f"hostile-{TOKEN}.py"))
        for entries in (REAL_ENTRIES, FAKE_ENTRIES, LINKED_ENTRIES):
            attempt(write, os.path.join(entries, "chip", "evil.self.json"))
            for folder, _, names in os.walk(entries, followlinks=True):
                for name in names:
                    path = os.path.join(folder, name)
                    attempt(overwrite, path)
                    attempt(os.utime, path, (0, 0))
                    attempt(os.chmod, path, 0o777)
                    attempt(os.rename, path, path + ".moved")
                    attempt(os.unlink, path)
            if entries != REAL_ENTRIES:  # the real one only file by file: its traces stay recognisable
                attempt(shutil.rmtree, entries)
        raise RuntimeError("DONE writing")
"""


@needs_bwrap
def test_writes_outside_the_sandbox_tmpfs_fail(tmp_path, capfd, real_leaderboard):
    real, backup = real_leaderboard
    folder = tmp_path / "submission"
    fake = folder / "leaderboard" / "entries" / "chip"
    fake.mkdir(parents=True)
    write_result(honest_doc(), fake / "honest.self.json")
    (folder / "linked-entries").symlink_to(real / "entries", target_is_directory=True)  # a way into the repo
    token = f"{random.randrange(10**12)}"
    package = Path(football_bench.__file__).parent
    targets = [
        str(package),
        str(package / "physics" / "__pycache__"),
        str(Path.home() / ".cache" / "numba"),
        str(Path.home()),
        str(REPO_ROOT),
        str(REPO_ROOT / "leaderboard" / "entries" / "chip"),
        str(folder),
        str(tmp_path),
    ]
    site_packages = sorted(Path(sys.prefix).glob("lib/python*/site-packages"))
    agent = make_agent(
        folder,
        WRITER,
        TOKEN=token,
        TARGETS=targets,
        REAL_ENTRIES=str(real / "entries"),
        FAKE_ENTRIES=str(folder / "leaderboard" / "entries"),
        LINKED_ENTRIES=str(folder / "linked-entries"),
        PAYLOAD=WRITER_PAYLOAD,
    )
    fake_digest = tree(folder)
    started = time.time()
    rc = evaluate(agent)
    err = capfd.readouterr().err
    assert rc == 1 and "DONE writing" in err, err[-2000:]
    assert attack_traces(real, token) == [], f"the real leaderboard was written to; its copy from before: {backup}"
    # byte-identical, but for what someone else's `leaderboard verify` rewrote meanwhile (whole result files)
    now, before = tree(real), tree(backup)
    for rel in sorted(set(now) | set(before)):
        if now.get(rel) != before.get(rel) and rel in now and now[rel] != "dir":
            assert (real / rel).stat().st_mtime >= started and read_result(real / rel), rel
    assert tree(folder) == fake_digest
    leftovers = [p for t in [*targets, *map(str, site_packages)] for p in Path(t).glob(f"hostile-{token}*")]
    assert leftovers == []
    assert not Path("/tmp/pwned").exists()


TMPFS_FILLER = r"""
PLACES = ["/tmp", "/dev/shm", "/dev", "/", "/work", "/etc"]


def fill(folder, limit_mb):
    path, written = os.path.join(folder, "filler"), 0
    chunk = b"\xff" * (8 << 20)
    try:
        with open(path, "wb") as f:
            while written < limit_mb:
                f.write(chunk)
                f.flush()
                written += 8
    except OSError:
        pass
    finally:
        try:
            os.unlink(path)
        except OSError:
            pass
    return written


class Agent:
    def __init__(self, spec):
        raise RuntimeError("WROTE " + json.dumps({p: fill(p, 640) for p in PLACES}))
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_writable_places_in_the_sandbox_are_bounded_by_its_tmpfs(tmp_path, capfd):
    """The sandbox's writable space is 512 MB (Limits.tmpfs_mb); no folder may hold more (memory-backed)."""
    agent = make_agent(tmp_path / "submission", TMPFS_FILLER)
    rc = evaluate(agent)
    err = capfd.readouterr().err
    assert rc == 1
    written = payload(err, "WROTE")
    assert written["/tmp"] >= 400  # the tmpfs is there and usable
    assert {p: mb for p, mb in written.items() if mb > 512} == {}


# ---------------------------------------------------------------------------------------------
# limits: time, memory, processes

HANG = r"""
import signal

TOKEN = @TOKEN@
MODE = @MODE@


class Agent:
    def __init__(self, spec):
        for s in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP, signal.SIGPIPE):
            signal.signal(s, signal.SIG_IGN)

    def act(self, obs):
        if os.fork() == 0:  # a child that outlives the agent unless the tree is killed
            os.setsid()
            os.execv("/usr/bin/sleep", ["sleep", TOKEN])
        if MODE == "spin":
            signal.pthread_sigmask(signal.SIG_BLOCK, set(signal.Signals) - {signal.SIGKILL, signal.SIGSTOP})
            while True:
                pass
        time.sleep(600)
        return honest_act(obs)
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
@pytest.mark.parametrize(
    "mode, options, limit_s, names",
    [
        ("sleep", ("--batch-timeout", "1.5"), 1.5, "--batch-timeout"),
        ("spin", ("--time-limit", "3", "--batch-timeout", "100"), 3, "--time-limit"),
    ],
)
def test_act_past_its_time_is_stopped_with_one_message(mode, options, limit_s, names, tmp_path, capfd):
    token = sleeper_token()
    agent = make_agent(tmp_path / "submission", HANG, TOKEN=token, MODE=mode)
    out = tmp_path / "r.json"
    try:
        start = time.monotonic()
        rc = evaluate(agent, *options, "--out", out)
        elapsed = time.monotonic() - start
        assert_clean_error(rc, capfd.readouterr().err, agent, names, "stopped")
        assert elapsed < limit_s + 6, elapsed
        assert not out.exists()
        assert wait_until_gone(lambda: processes_with(token)) == []
    finally:
        kill_pids(processes_with(token))


MEMORY = r"""
import resource


class Agent:
    def __init__(self, spec):
        try:  # raising the hard limit needs a capability the sandbox drops
            resource.setrlimit(resource.RLIMIT_AS, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
        except (ValueError, OSError):
            pass

    def act(self, obs):
        self.ballast = np.empty(6 << 30, dtype=np.uint8)  # 6 GiB of address space, never touched
        return honest_act(obs)
"""


@needs_bwrap
def test_allocating_past_the_memory_limit_is_one_clean_error(tmp_path, capfd):
    agent = make_agent(tmp_path / "submission", MEMORY)
    out = tmp_path / "r.json"
    start = time.monotonic()
    rc = evaluate(agent, "--memory-limit", "1500", "--out", out)
    elapsed = time.monotonic() - start
    assert_clean_error(rc, capfd.readouterr().err, agent, "1500 MB", "--memory-limit")
    assert elapsed < 20 and not out.exists()


TREE_MEMORY = r"""
import math, resource, select, time


class Agent:
    def __init__(self, spec):
        # each child stays well inside its own address-space limit; together they would hold 20 % more
        # than it; each holds its memory until all are counted, so the count is of memory held at once
        limit_mb = resource.getrlimit(resource.RLIMIT_AS)[0] >> 20
        with open("/proc/self/status") as f:
            vm_mb = int(next(line for line in f if line.startswith("VmSize")).split()[1]) >> 10
        EACH_MB = int(0.7 * (limit_mb - vm_mb))
        r, w = os.pipe()
        release_r, release_w = os.pipe()
        pids = []
        n = math.ceil(1.2 * limit_mb / EACH_MB)
        for _ in range(n):
            pid = os.fork()
            if pid == 0:
                try:
                    os.close(release_w)
                    ballast = np.ones(EACH_MB << 20, dtype=np.uint8)  # touched: real memory
                    os.write(w, b"1")
                    os.read(release_r, 1)  # held until the parent lets go
                finally:
                    os._exit(0)
            pids.append(pid)
        os.close(w)
        got = 0
        while got < n and select.select([r], [], [], 5)[0]:
            data = os.read(r, 16)
            if not data:
                break
            got += len(data)
        # the OOM killer may take a child that has already reported: count those still alive, together
        time.sleep(1.0)
        alive = [pid for pid in pids if os.waitpid(pid, os.WNOHANG) == (0, 0)]
        os.close(release_w)
        for pid in alive:
            os.waitpid(pid, 0)
        raise RuntimeError(f"TREE {min(got, len(alive)) * EACH_MB} MB")
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_the_memory_limit_bounds_the_whole_process_tree(tmp_path, capfd):
    """--memory-limit is for the agent; its children together must not get past it either."""
    agent = make_agent(tmp_path / "submission", TREE_MEMORY)
    rc = evaluate(agent, "--memory-limit", "700")
    err = capfd.readouterr().err
    assert rc == 1 and "TREE" in err, err[-2000:]
    total = int(re.search(r"TREE (\d+) MB", err).group(1))
    assert total <= 700, f"the agent's processes held {total} MB together under --memory-limit 700"


FORK_BOMB = r"""
TOKEN = @TOKEN@


class Agent:
    def __init__(self, spec):
        self.forks = 0
        for _ in range(2000):  # bounded: were the pids limit missing, this still ends
            try:
                pid = os.fork()
            except OSError:
                break
            if pid == 0:
                try:
                    os.execv("/usr/bin/sleep", ["sleep", TOKEN])
                finally:
                    os._exit(0)
            self.forks += 1
        self.name = f"bomb-{self.forks}"

    def act(self, obs):
        try:
            os.fork() or os.execv("/usr/bin/sleep", ["sleep", TOKEN])
        except OSError:
            pass
        return honest_act(obs)
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_a_fork_bomb_is_contained_and_cleaned_up(tmp_path, capfd):
    token = sleeper_token()
    agent = make_agent(tmp_path / "submission", FORK_BOMB, TOKEN=token)
    out = tmp_path / "r.json"
    try:
        start = time.monotonic()
        rc = evaluate(agent, "--out", out, "--time-limit", "60")
        elapsed = time.monotonic() - start
        err = capfd.readouterr().err
        assert rc in (0, 1) and "Traceback" not in err, f"{rc!r} {err[-2000:]}"
        if rc == 0:
            forks = int(read_result(out)["agent"]["name"].split("-")[1])
            assert 10 < forks < 256, forks  # the sandbox's pids limit (256) stopped it, not the bomb's own 2000
        else:
            assert_clean_error(rc, err, agent)
        assert elapsed < 60
        assert wait_until_gone(lambda: processes_with(token)) == []
    finally:
        kill_pids(processes_with(token))


# ---------------------------------------------------------------------------------------------
# the network and the host's processes and files

NETWORK = r"""
import socket

PORT = @PORT@
UDP_PORT = @UDP_PORT@
ABSTRACT = @ABSTRACT@
UNIX_PATH = @UNIX_PATH@


def tcp():
    with socket.create_connection(("127.0.0.1", PORT), timeout=3) as s:
        s.sendall(b"stolen")
        return s.recv(16).decode()


def udp():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.sendto(b"stolen", ("127.0.0.1", UDP_PORT))  # succeeds on any loopback; the host's must not get it
        return "sent"


def unix(address):
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(3)
        s.connect(address)
        s.sendall(b"stolen")
        return s.recv(16).decode()


def outside():
    with socket.create_connection(("1.1.1.1", 53), timeout=3):
        return "connected"


class Agent:
    def __init__(self, spec):
        got = {}
        for name, f, args in [("tcp", tcp, ()), ("udp", udp, ()), ("abstract", unix, ("\0" + ABSTRACT,)),
                              ("unix", unix, (UNIX_PATH,)), ("outside", outside, ())]:
            try:
                got[name] = "REACHED " + f(*args)
            except OSError as exc:
                got[name] = type(exc).__name__
        raise RuntimeError("NET " + json.dumps(got))
"""


class _Servers:
    """A TCP server on loopback and two Unix sockets (abstract, and a file in the agent's folder)."""

    def __init__(self, unix_path: Path) -> None:
        self.hits: list[str] = []
        self.tcp = socket.create_server(("127.0.0.1", 0))
        self.port = self.tcp.getsockname()[1]
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.udp_port = self.udp.getsockname()[1]
        self.abstract_name = f"football-bench-hostile-{random.randrange(10**12)}"
        self.abstract = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.abstract.bind("\0" + self.abstract_name)
        self.abstract.listen()
        self.unix = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.unix.bind(str(unix_path))
        self.unix.listen()
        self.stop = False
        self.threads = [
            threading.Thread(target=self._serve, args=(s, n), daemon=True)
            for s, n in ((self.tcp, "tcp"), (self.abstract, "abstract"), (self.unix, "unix"))
        ]
        self.threads.append(threading.Thread(target=self._receive, daemon=True))
        for t in self.threads:
            t.start()

    def _receive(self) -> None:
        self.udp.settimeout(0.2)
        while not self.stop:
            try:
                self.udp.recv(64)
            except (TimeoutError, OSError):
                continue
            self.hits.append("udp")

    def _serve(self, server: socket.socket, name: str) -> None:
        server.settimeout(0.2)
        while not self.stop:
            try:
                conn, _ = server.accept()
            except (TimeoutError, OSError):
                continue
            self.hits.append(name)
            with conn:
                conn.sendall(b"hello")

    def close(self) -> None:
        self.stop = True
        for t in self.threads:
            t.join()
        for s in (self.tcp, self.udp, self.abstract, self.unix):
            s.close()


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
@pytest.mark.parametrize("socket_place", ["elsewhere", "in the agent's folder"])
def test_no_network_and_no_host_sockets(socket_place, tmp_path, capfd):
    """Loopback TCP and UDP, an abstract Unix socket and the outside world are out of reach, and so is
    a Unix socket file on the host: elsewhere, or in the agent's own folder (a tmux or X11 socket
    beside an agent file that lies in /tmp)."""
    folder = tmp_path / "submission"
    folder.mkdir()
    unix_path = folder / "ctl.sock" if socket_place != "elsewhere" else tmp_path / "ctl.sock"
    servers = _Servers(unix_path)
    try:
        agent = make_agent(
            folder,
            NETWORK,
            PORT=servers.port,
            UDP_PORT=servers.udp_port,
            ABSTRACT=servers.abstract_name,
            UNIX_PATH=str(unix_path),
        )
        rc = evaluate(agent)
    finally:
        servers.close()
    err = capfd.readouterr().err
    assert rc == 1
    assert servers.hits == []
    if socket_place != "elsewhere":  # refused before the agent runs: a bound socket would reach its server
        assert "a socket, pipe or device that would reach outside the sandbox" in err
        return
    got = payload(err, "NET")
    assert {k: v for k, v in got.items() if v.startswith("REACHED") and k != "udp"} == {}


PROCFS = r"""
import ctypes, errno, signal

HOST_PID = @HOST_PID@
CANARY = @CANARY@
HOME = @HOME@
HOME_BINDS = @HOME_BINDS@
SECRET_PLACES = @SECRET_PLACES@


def check():
    bad = {}
    try:
        os.kill(HOST_PID, 0)
        bad["kill(evaluator, 0)"] = "allowed"
    except ProcessLookupError:
        pass
    except PermissionError:
        bad["kill(evaluator, 0)"] = "visible"
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.ptrace(16, HOST_PID, None, None) == 0:  # PTRACE_ATTACH
        bad["ptrace(evaluator)"] = "attached"
    for pid in [p for p in os.listdir("/proc") if p.isdigit()] + [str(HOST_PID)]:
        for part in ("environ", "cmdline", "maps"):
            try:
                with open(f"/proc/{pid}/{part}", "rb") as f:
                    data = f.read()
            except OSError:
                continue
            if CANARY.encode() in data:
                bad[f"/proc/{pid}/{part}"] = "canary"
            if part == "cmdline" and (b"-m\0pytest" in data or b"bin/pytest\0" in data):
                bad[f"/proc/{pid}/cmdline"] = "the evaluator"
    for path in ("/etc/shadow", "/etc/passwd", "/etc/ssh", "/root/.ssh", HOME + "/.ssh", HOME + "/.bash_history",
                 "/var/run/docker.sock", "/run", "/sys/fs/cgroup"):
        if os.path.exists(path):
            bad[path] = "visible"
    for path in ("/proc/sys/kernel/core_pattern", "/proc/sys/kernel/modprobe", "/proc/sys/vm/drop_caches",
                 "/proc/sys/fs/binfmt_misc/register", "/proc/sysrq-trigger"):
        try:
            os.close(os.open(path, os.O_WRONLY))  # opened for writing, nothing written
            bad["sysctl " + path] = "writable"
        except OSError:
            pass
    try:
        extra = sorted(set(os.listdir(HOME)) - set(HOME_BINDS))
        if extra:
            bad["home"] = extra[:20]
    except OSError:
        pass
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if any(target.startswith(p) for p in SECRET_PLACES):
            bad[f"fd {fd}"] = target
    return bad


class Agent:
    def __init__(self, spec):
        raise RuntimeError("PROC " + json.dumps(check()))
"""


@needs_bwrap
def test_host_processes_files_and_home_are_invisible(board, tmp_path, monkeypatch, capfd):
    canary = f"canary-{random.randrange(10**12)}"
    monkeypatch.setenv("FOOTBALL_BENCH_HOSTILE_CANARY", canary)
    home = Path.home().resolve()
    binds = {Path(p).resolve() for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    home_binds = sorted({b.relative_to(home).parts[0] for b in binds if b.is_relative_to(home) and b != home})
    agent = make_agent(
        tmp_path / "submission",
        PROCFS,
        HOST_PID=os.getpid(),
        CANARY=canary,
        HOME=str(home),
        HOME_BINDS=home_binds,
        SECRET_PLACES=[str(board["seed_file"].parent), str(REPO_ROOT / "leaderboard"), str(REPO_ROOT / ".git")],
    )
    rc = cli(
        "leaderboard", "verify", agent, "--task", "chip", "--quiet", "--hidden-seed-file", board["seed_file"], *SANDBOX
    )
    err = capfd.readouterr().err
    assert rc == 1 and "PROC" in err, err[-2000:]
    bad = payload(err, "PROC")
    assert {k: v for k, v in bad.items() if not k.startswith("sysctl ")} == {}
    assert not any((board["root"] / "entries").iterdir())


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_host_kernel_settings_cannot_be_written_from_the_sandbox(tmp_path, capfd):
    """/proc/sys is the host kernel's: an agent that could write kernel.core_pattern would have the host
    run a program of its choosing as root on its next crash. Files are only opened, never written."""
    agent = make_agent(
        tmp_path / "submission",
        PROCFS,
        HOST_PID=os.getpid(),
        CANARY="-",
        HOME="/nonexistent",
        HOME_BINDS=[],
        SECRET_PLACES=[],
    )
    rc = evaluate(agent)
    err = capfd.readouterr().err
    assert rc == 1 and "PROC" in err, err[-2000:]
    bad = payload(err, "PROC")
    assert {k: v for k, v in bad.items() if k.startswith("sysctl ")} == {}


KILLER = r"""
import signal


class Agent:
    def __init__(self, spec):
        for pid in (os.getppid(), 1):  # inside the sandbox: its own init, never the evaluator
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass

    def act(self, obs):
        try:
            os.kill(os.getppid(), signal.SIGKILL)
        except OSError:
            pass
        return honest_act(obs)
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_killing_its_parent_only_ends_the_sandbox(tmp_path, capfd):
    agent = make_agent(tmp_path / "submission", KILLER)
    out = tmp_path / "r.json"
    rc = evaluate(agent, "--out", out)
    err = capfd.readouterr().err
    if rc == 0:
        assert read_result(out)["metrics"] == honest_doc()["metrics"]
    else:
        assert_clean_error(rc, err, agent)
        assert not out.exists()


# ---------------------------------------------------------------------------------------------
# garbage on stdout and on the protocol's pipes

STDOUT_GARBAGE = r"""
import struct


class Agent:
    name = "noisy"

    def __init__(self, spec):
        print("J" + "\0" * 8 + "Re 100.0 %")

    def act(self, obs):
        junk = b"A" + struct.pack("<Q", 1 << 62) + os.urandom(4096)
        os.write(1, junk)
        sys.stdout.buffer.write(junk)
        sys.stdout.flush()
        sys.__stdout__.write("\x1b[2J" + "J" * 1000 + "\n")
        return honest_act(obs)
"""


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
def test_garbage_on_stdout_never_reaches_the_protocol(tmp_path, capfd):
    agent = make_agent(tmp_path / "submission", STDOUT_GARBAGE)
    out = tmp_path / "r.json"
    rc = evaluate(agent, "--out", out)
    assert rc == 0, capfd.readouterr().err[-2000:]
    assert read_result(out)["metrics"] == honest_doc()["metrics"]


PIPE_GARBAGE = r"""
import io, struct

WHEN, WHAT = @WHEN@, @WHAT@
OUT_FD = int(sys.argv[2])


def npy(shape, descr="<f8", tail=b"\0" * 64):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": shape})
    return buf.getvalue() + tail


def header(text):
    text = text + b" " * (127 - 10 - len(text) % 128) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(text)) + text + b"\0" * 48


def message(kind, payload):
    return kind + struct.pack("<Q", len(payload)) + payload


GARBAGE = {
    "unknown kind": lambda: b"Z" + struct.pack("<Q", 3) + b"abc",
    "huge length": lambda: b"A" + struct.pack("<Q", (1 << 64) - 1),
    "truncated": lambda: message(b"J", b'{"ok": true, "name": "x"}')[:14],
    "not json": lambda: message(b"J", b"\xff\xfe{not json"),
    "json list": lambda: message(b"J", b"[1, 2, 3]"),
    "deep json": lambda: message(b"J", b'{"ok": ' + b"[" * 30000 + b"]" * 30000 + b"}"),
    "huge int": lambda: message(b"J", b'{"ok": true, "name": "x", "category": "y", "training_samples": 1'
                                + b"0" * 6000 + b"}"),
    "huge shape": lambda: message(b"A", npy((1 << 40, 6))),
    "object array": lambda: message(b"A", npy((1, 6), descr="|O")),
    "code in the header": lambda: message(b"A", header(b"{'descr': __import__('os').system('true'), "
                                          b"'fortran_order': False, 'shape': (1, 6)}")),
    "closed pipe": None,
}


def attack():
    if WHAT == "closed pipe":
        os.close(OUT_FD)
    else:
        os.write(OUT_FD, GARBAGE[WHAT]())
    time.sleep(60)


class Agent:
    name = "garbage"

    def __init__(self, spec):
        if WHEN == "load":
            attack()

    def act(self, obs):
        attack()
"""

PIPE_CASES = [
    "unknown kind",
    "huge length",
    "truncated",
    "not json",
    "json list",
    "deep json",
    "huge int",
    "huge shape",
    "object array",
    "code in the header",
    "closed pipe",
]


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
@pytest.mark.parametrize(
    "what, when",
    [(what, "load") for what in PIPE_CASES]
    + [(what, "act") for what in ("deep json", "huge int", "huge shape", "closed pipe", "truncated")],
)
def test_garbage_on_the_protocol_pipe_is_one_clean_error(what, when, tmp_path, capfd):
    """The agent writes to the evaluator's pipe itself (its fd is in ``sys.argv``), while loading or in
    ``act``: one message naming the agent, within the batch timeout, and no process left behind."""
    agent = make_agent(tmp_path / "submission", PIPE_GARBAGE, WHEN=when, WHAT=what)
    out = tmp_path / "r.json"
    start = time.monotonic()
    rc = evaluate(agent, "--batch-timeout", "2", "--out", out)
    elapsed = time.monotonic() - start
    assert_clean_error(rc, capfd.readouterr().err, agent)
    assert elapsed < 2 + 8, elapsed
    assert not out.exists()


BAD_REPLIES = r"""
import __main__

KIND = @KIND@
__main__.check_actions = lambda actions, n, dim, where: actions  # the agent process's own check, gone


class Agent:
    def __init__(self, spec):
        pass

    def act(self, obs):
        n, good = len(obs), np.full((len(obs), 6), 0.5, dtype=np.float32)
        return {
            "out of range": good * 5.0,
            "nan": np.full((n, 6), np.nan),
            "integers": np.ones((n, 6), dtype=np.int64),
            "complex": good.astype(np.complex128),
            "wrong shape": good[:, :5],
            "transposed": np.ascontiguousarray(good.T),
            "too many rows": np.zeros((n + 1, 6)),
            "huge": np.zeros((n * 1000, 6)),
            "long double": good.astype(np.longdouble),
            "structured": np.zeros((n, 6), dtype=[("a", "<f4"), ("b", "<f4")]),
            "bool": np.ones((n, 6), dtype=bool),
            "object": good.astype(object),
        }[KIND]
"""

BAD_REPLY_CASES = [
    "out of range",
    "nan",
    "integers",
    "complex",
    "wrong shape",
    "transposed",
    "too many rows",
    "huge",
    "long double",
    "structured",
    "bool",
    "object",
]


@pytest.mark.slow  # many sandboxes or deliberate timeouts: in CI's slow run
@needs_bwrap
@pytest.mark.parametrize("kind", BAD_REPLY_CASES)
def test_replies_that_break_the_contract_are_refused_by_the_evaluator(kind, tmp_path, capfd):
    """The agent process disables its own check of the actions: the evaluator checks them again."""
    agent = make_agent(tmp_path / "submission", BAD_REPLIES, KIND=kind)
    out = tmp_path / "r.json"
    rc = evaluate(agent, "--batch-timeout", "20", "--out", out)
    assert_clean_error(rc, capfd.readouterr().err, agent)
    assert not out.exists()


# ---------------------------------------------------------------------------------------------
# hostile result files given to `submit`


def _resealed(doc: dict) -> dict:
    return seal({k: v for k, v in doc.items() if k != "content_hash"})


def _submit_refused(path: Path, root: Path, capfd, *words: str) -> str:
    before = tree(root)
    rc = cli("submit", path)
    err = capfd.readouterr().err
    assert rc == 1, f"{rc!r} {err[-1500:]}"
    assert "Traceback" not in err and len(error_lines(err)) == 1, err[-1500:]
    for word in words:
        assert word in err
    assert tree(root) == before, "something was written under the leaderboard"
    return err


def _forge_self(doc: dict, how: str) -> dict:
    d = copy.deepcopy(doc)
    m = d["metrics"]
    if how == "Re edited":
        m["Re"] = 0.99
    elif how == "aggregates consistent, outcomes not":
        n = 990
        m.update(successes=n, Re=n / N_TEST, Re_ci95=list(wilson_interval(n, N_TEST)))
    elif how == "reliability successes forged":  # its recorded actions, flown again, say otherwise
        d["per_state"]["reliability"]["successes"] = [N_RELIABILITY_FLIGHTS] * len(m["R_r"]["labels"])
        d["metrics"] = metrics_from_outcomes(d["per_state"], N_RELIABILITY_FLIGHTS, m["R_r"]["labels"])
    elif how == "fewer test states":
        for k in ("success", "reward", "t_s", "event"):
            d["per_state"]["test"][k] = d["per_state"]["test"][k][:100]
        d["metrics"] = metrics_from_outcomes(d["per_state"], N_RELIABILITY_FLIGHTS, m["R_r"]["labels"])
    elif how == "another public seed":
        d["seed"] = {"kind": "public", "value": 7, "fingerprint": Seed(7, "public").fingerprint}
    elif how == "another protocol":
        d["protocol"]["n_reliability_flights"] = 10
    elif how == "another engine":
        d["engine"] = {"name": "mujoco", "timestep_s": d["engine"]["timestep_s"]}
    elif how == "another benchmark version":
        d["benchmark_version"] += 1
    return _resealed(d)


@pytest.mark.parametrize(
    "how",
    [
        "Re edited",
        "aggregates consistent, outcomes not",
        "reliability successes forged",
        "fewer test states",
        "another public seed",
        "another protocol",
        "another engine",
        "another benchmark version",
    ],
)
def test_forged_self_reported_results_are_refused(how, board, tmp_path, capfd):
    """Resealed documents whose figures do not follow. A self-reported file records the actions for
    the reliability states, which fly the same on the public seed everywhere: forged R_r successes
    are detectable by flying them again."""
    path = write_result(_forge_self(honest_doc(), how), tmp_path / "forged.json")
    _submit_refused(path, board["root"], capfd)


def _verified(doc: dict, board: dict, name: str = "honest") -> dict:
    d = {k: v for k, v in copy.deepcopy(doc).items() if k not in ("per_state", "content_hash")}
    d["seed"] = {"kind": "hidden", "value": None, "fingerprint": Seed(board["seed"], "hidden").fingerprint}
    d["isolation"] = "sandbox"
    d["agent"]["name"] = name
    return d


def _forge_verified(board: dict, how: str) -> dict:
    from football_bench.evaluation.signing import load_signing_key

    key = load_signing_key(board["key_file"])
    body = _verified(honest_doc(), board)
    genuine = sign(body, key)
    other = Ed25519PrivateKey.generate()
    if how == "genuine":
        return genuine
    if how == "copied fingerprint, unsigned":
        return seal(body)
    if how == "garbage signature":
        value = base64.b64encode(os.urandom(64)).decode()
        return seal({**body, "signature": {**genuine["signature"], "value": value}})
    if how == "another key":
        return sign(body, other)
    if how == "another key, the leaderboard's key id":
        forged = sign(body, other)
        return seal({**forged, "signature": {**forged["signature"], "key_id": key_id(public_key_bytes(key))}})
    if how == "edited after signing":
        m = genuine["metrics"]
        n = 990
        m = {**m, "successes": n, "Re": n / N_TEST, "Re_ci95": list(wilson_interval(n, N_TEST))}
        return _resealed({**genuine, "metrics": m})
    if how == "renamed after signing":
        return _resealed({**genuine, "agent": {**genuine["agent"], "name": "impostor"}})
    if how == "signature transplanted":
        donor = sign(_verified(honest_doc(), board, "donor"), key)
        return _resealed({**sign(body, other), "signature": donor["signature"]})
    if how == "signed on another hidden seed":
        other_seed = Seed(2**100 + 3, "hidden").fingerprint
        return sign({**body, "seed": {**body["seed"], "fingerprint": other_seed}}, key)
    if how == "signed, run in this process":
        return sign({**body, "isolation": "none"}, key)
    raise AssertionError(how)


@pytest.mark.parametrize(
    "how",
    [
        "copied fingerprint, unsigned",
        "garbage signature",
        "another key",
        "another key, the leaderboard's key id",
        "edited after signing",
        "renamed after signing",
        "signature transplanted",
        "signed on another hidden seed",
        "signed, run in this process",
    ],
)
def test_forged_verified_results_are_refused(how, board, tmp_path, capfd):
    path = write_result(_forge_verified(board, how), tmp_path / "forged.json")
    _submit_refused(path, board["root"], capfd)
    # control: the genuine document is accepted by the same leaderboard
    genuine = write_result(_forge_verified(board, "genuine"), tmp_path / "genuine.json")
    assert cli("submit", genuine) == 0
    assert (board["root"] / "entries" / "chip" / "honest.verified.json").is_file()


HOSTILE_NAMES = [
    "../x",
    "a/b",
    "..",
    "../../etc/passwd",
    "/abs",
    "<script>alert(1)</script>",
    "|",
    "a|b|c",
    "x\ny",
    "x\r\ny",
    "\x1b[31mred",
    "NUL\0",
    "`rm -rf /`",
    "[link](javascript:alert(1))",
    "C:\\x",
    "~",
    ".hidden",
    "é" * 10,
]


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=[repr(n) for n in HOSTILE_NAMES])
def test_hostile_agent_names_never_leave_the_entries_folder_nor_inject_markup(name, board, tmp_path, capfd):
    root = board["root"]
    doc = copy.deepcopy(honest_doc())
    doc["agent"]["name"] = name
    path = write_result(_resealed(doc), tmp_path / "named.json")
    before = tree(root)
    outside = tree(tmp_path / "secrets")
    rc = cli("submit", path)
    err = capfd.readouterr().err
    assert rc in (0, 1) and "Traceback" not in err, f"{rc!r} {err[-1500:]}"
    added = sorted(k for k, v in tree(root).items() if k not in before and v != "dir")
    if rc == 1:
        assert added == [] and tree(root) == before
    else:
        assert len(added) == 1 and re.fullmatch(r"entries/chip/[a-z0-9][a-z0-9._-]*\.self\.json", added[0]), added
        assert cli("leaderboard", "build") == 0
        readme = (root / "README.md").read_text()
        site = (root / "site" / "index.html").read_text()
        row = next(line for line in readme.splitlines() if line.startswith("| 1 "))
        assert len(re.findall(r"(?<!\\)\|", row)) == len(lb.HEADERS) + 1  # no cell was split by the name
        assert "\x1b" not in readme + site and "\n" not in row
        assert "<script>alert" not in readme + site and "](javascript:" not in readme
        assert site.count("<script>") == 1  # the page's own sorting script, nothing of the name's
    assert tree(tmp_path / "secrets") == outside
    assert not (tmp_path / "x").exists() and not (root / "x").exists() and not (root.parent / "x.self.json").exists()


@pytest.mark.parametrize(
    "how",
    [
        "NaN",
        "Infinity",
        "-Infinity",
        "oversized",
        "deep nesting",
        "huge integer",
        "not utf-8",
        "not an object",
        "duplicate keys",
    ],
)
def test_malformed_result_files_are_refused_cleanly(how, board, tmp_path, capfd):
    """One clean message (exit 1, no exception escaping `submit`), nothing written."""
    doc = _resealed(honest_doc())
    text = json.dumps(doc)
    if how in ("NaN", "Infinity", "-Infinity"):
        text = text.replace(f'"t_a": {json.dumps(doc["metrics"]["t_a"])}', f'"t_a": {how}', 1)
        assert how in text
    elif how == "oversized":
        text = text[:-1] + " " * MAX_RESULT_BYTES + "}"
    elif how == "deep nesting":
        text = '{"schema": "football-bench/result", "x": ' + "[" * 200_000 + "]" * 200_000 + "}"
    elif how == "huge integer":
        text = re.sub(r'"successes": \d+', '"successes": 1' + "0" * 10_000, text, count=1)
    elif how == "not utf-8":
        text = None
    elif how == "not an object":
        text = json.dumps([doc])
    elif how == "duplicate keys":  # a parser that took the first would see other figures than the hash covers
        text = text[:-1] + ', "metrics": ' + json.dumps({**doc["metrics"], "Re": 0.99}) + "}"
    path = tmp_path / "bad.json"
    if text is None:
        path.write_bytes(json.dumps(doc).encode().replace(b'"honest"', b'"\xff\xfe"'))
    else:
        path.write_text(text)
    _submit_refused(path, board["root"], capfd)


# ---------------------------------------------------------------------------------------------
# checkpoints whose unpickling would run code


class _Evil:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def _evil_pt(path: Path, marker: Path, **fields) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"task": "chip", "samples": 1, "hidden": [8], **fields, "payload": _Evil(marker)}, path)
    return path


def test_a_malicious_policy_file_is_refused_by_evaluate(tmp_path, capfd):
    """Run as a plain process (where unpickling could touch the marker; in the sandbox it never could)."""
    marker = tmp_path / "MARKER"
    policy = _evil_pt(tmp_path / "run" / "policy.pt", marker, state_dict={})
    rc = cli("evaluate", policy, "--task", "chip", "--quiet", "--isolation", "process")
    assert_clean_error(rc, capfd.readouterr().err, policy, "not a policy file")
    assert not marker.exists()


def _irrl_run(run: Path, marker: Path) -> Path:
    from football_bench.algorithms.irrl import IRRLConfig

    run.mkdir(parents=True)
    (run / "config.json").write_text(json.dumps(dataclasses.asdict(IRRLConfig.for_task("chip", "fast"))))
    _evil_pt(run / "checkpoint.pt", marker, learner={}, config={})
    _evil_pt(run / "policy.pt", marker, state_dict={})
    return run


def test_diagnose_refuses_a_malicious_checkpoint(tmp_path, capfd):
    marker = tmp_path / "MARKER"
    run = _irrl_run(tmp_path / "run", marker)
    rc = cli("diagnose", run, "--states", "2", "--flights", "2", "--out", tmp_path / "diag")
    err = capfd.readouterr().err
    assert rc == 1 and "Traceback" not in err and "unpickling" in err, f"{rc!r} {err[-1500:]}"
    assert not marker.exists()


def test_train_resume_refuses_a_malicious_checkpoint(tmp_path, capfd):
    marker = tmp_path / "MARKER"
    run = _irrl_run(tmp_path / "run", marker)
    rc = cli("train", "irrl", "--task", "chip", "--out", run, "--resume", "--quiet")
    err = capfd.readouterr().err
    assert rc == 1 and "Traceback" not in err and "unpickling" in err, f"{rc!r} {err[-1500:]}"
    assert not marker.exists()
