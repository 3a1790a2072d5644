"""Agent files run in their own process, sandboxed where the machine allows (SPEC §10).

The evaluator keeps every seed, state generator and flight to itself: the agent process
(:mod:`football_bench.evaluation.child`) only ever receives the task's spec and batches of
observations, and answers with actions over a pipe. On Linux with bubblewrap the process gets
new user, PID, IPC, UTS and network namespaces, sees the Python installation, the package and
its own folder read-only and a private tmpfs as its only writable place; the repository's
leaderboard, results and git folder and any secret file are masked. Without bubblewrap it
still runs in a plain child process with a cleared environment and the same limits, and the
result records ``isolation: "process"``. Limits: address space, CPU time, open files and
processes (a pids cgroup where one can be made), a wall-clock budget for the whole run and a
timeout per batch, enforced by the evaluator, which kills the process tree when one runs out.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import resource
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from football_bench.constants import REPO_ROOT
from football_bench.evaluation import wire
from football_bench.evaluation.contract import CATEGORIES, AgentError, TaskSpec, task_spec
from football_bench.evaluation.harness import Result, evaluate
from football_bench.evaluation.limits import Limits
from football_bench.evaluation.protocol import HIDDEN_SEED_FILE_ENV, PUBLIC, Seed
from football_bench.evaluation.signing import key_path_for
from football_bench.physics.aero import DEFAULT_AERO
from football_bench.tasks import Task, get_task

ISOLATIONS = ("sandbox", "process")
"""How an agent file runs: ``sandbox`` (bubblewrap) or ``process`` (a plain child process)."""
MASKED_REPO_PARTS = ("leaderboard", "results", "runs", ".git")
"""Folders of the repository that an agent never sees, even when its file lies in the repository."""
PASSED_ENV = (
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "NUMBA_NUM_THREADS",
    "OPENBLAS_CORETYPE",
    "OPENBLAS_L2_SIZE",
)
"""The only variables of the evaluator's environment that reach the agent (thread counts, BLAS kernel)."""
_ETC = ("ld.so.cache", "ld.so.conf", "ld.so.conf.d", "alternatives", "localtime")
MAX_MESSAGE_CHARS = 2000


@functools.cache
def bubblewrap_available() -> bool:
    """Whether bubblewrap can make the namespaces here (it needs unprivileged or root user namespaces)."""
    if shutil.which("bwrap") is None:
        return False
    probe = ["bwrap", "--unshare-all", "--die-with-parent", "--ro-bind", "/", "/", "true"]
    try:
        return subprocess.run(probe, capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def resolve_isolation(isolation: str) -> str:
    """``auto`` is ``sandbox`` where bubblewrap works, else ``process``; ``sandbox`` demanded and
    impossible is an error that says what to install."""
    if isolation == "auto":
        return "sandbox" if bubblewrap_available() else "process"
    if isolation == "sandbox" and not bubblewrap_available():
        raise AgentError(
            "the sandbox needs bubblewrap with user namespaces: install it (Debian: apt-get install bubblewrap) "
            "or run with --isolation process (a plain child process; verified entries refuse it)."
        )
    if isolation not in ISOLATIONS:
        raise ValueError(f"isolation must be auto, sandbox or process, not {isolation!r}.")
    return isolation


def _child_env(tmp: str) -> dict[str, str]:
    env = {"PATH": "/usr/bin:/bin", "HOME": tmp, "TMPDIR": tmp, "LANG": "C.UTF-8", "MPLCONFIGDIR": tmp}
    env["NUMBA_CACHE_DIR"] = os.path.join(tmp, "numba")
    env.update({k: os.environ[k] for k in PASSED_ENV if k in os.environ})
    return env


def _package_dirs() -> list[Path]:
    """The folders the package imports from: ``football_bench`` and ``football_bench.assets``,
    which an editable install maps to the checkout's ``assets/``."""
    from football_bench import assets

    return [Path(__file__).resolve().parents[1], *(Path(p).resolve() for p in assets.__path__)]


def secret_paths(extra: Iterable[str | Path | None] = ()) -> list[Path]:
    """Files and folders an agent must never see: the repository's leaderboard, results, runs and
    git folder, the hidden-seed file named by the environment, and ``extra`` (seed and key
    files), each seed file with the signing key beside it."""
    paths = [REPO_ROOT / part for part in MASKED_REPO_PARTS]
    seeds = [Path(p) for p in (*extra, os.environ.get(HIDDEN_SEED_FILE_ENV)) if p]
    paths += seeds + [key_path_for(p) for p in seeds]
    return [p.resolve() for p in paths]


SHARED_PLACES = ("/tmp", "/var/tmp", "/run", "/var/run", "/dev", "/proc", "/sys")
"""Folders other programs share (and keep sockets in): an agent's folder is never one of them."""
MAX_FOLDER_ENTRIES = 50_000


def _agent_folder(path: Path, secrets: Iterable[Path]) -> Path:
    """The folder the sandbox binds for ``path``: refused when it is or holds the home folder or a
    shared place, or holds sockets, pipes or devices (a read-only bind still lets an agent
    connect to a socket, and through it to a program outside)."""
    folder = path.resolve().parent
    home = Path.home().resolve()
    for place, what in [(home, "your home folder"), *((Path(p), p) for p in SHARED_PLACES)]:
        if place.exists() and place.resolve().is_relative_to(folder):
            raise AgentError(
                f"{path}: the sandbox shows the agent its own folder, and {folder} is or holds {what}; "
                "move the agent file (and its weights) into a folder of their own."
            )
    skip = {Path(p).resolve() for p in (sys.prefix, sys.base_prefix)} | set(secrets) | {folder / ".git"}
    seen = 0
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if Path(root, d) not in skip]
        seen += len(dirs) + len(files)
        if seen > MAX_FOLDER_ENTRIES:
            raise AgentError(
                f"{path}: its folder {folder} holds more than {MAX_FOLDER_ENTRIES:,} files; give the agent file "
                "(and its weights) a folder of their own."
            )
        for name in files:
            mode = os.lstat(os.path.join(root, name)).st_mode
            if stat.S_ISSOCK(mode) or stat.S_ISFIFO(mode) or stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
                raise AgentError(
                    f"{path}: its folder holds {os.path.join(root, name)}, a socket, pipe or device that would "
                    "reach outside the sandbox; give the agent file a folder of its own."
                )
    return folder


def bwrap_command(agent_dir: Path, secrets: Iterable[Path], limits: Limits, env: dict[str, str]) -> list[str]:
    """The bubblewrap command line: namespaces, read-only binds, masks over secrets, a private /tmp."""
    cmd = ["bwrap", "--unshare-user", "--unshare-pid", "--unshare-ipc", "--unshare-net", "--unshare-uts"]
    cmd += ["--unshare-cgroup-try", "--die-with-parent", "--new-session", "--cap-drop", "ALL", "--clearenv"]
    tmpfs = str(limits.tmpfs_mb << 20)
    cmd += ["--proc", "/proc"]
    for kernel in ("/proc/sys", "/proc/sysrq-trigger", "/proc/irq", "/proc/bus"):
        if Path(kernel).exists():  # the host's kernel settings: as root, writable unless bound read-only
            cmd += ["--ro-bind", kernel, kernel]
    cmd += ["--dev", "/dev", "--size", tmpfs, "--tmpfs", "/dev/shm", "--remount-ro", "/dev"]
    cmd += ["--size", tmpfs, "--tmpfs", "/tmp"]
    cmd += ["--ro-bind", "/usr", "/usr"]
    for top in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        host = Path("/") / top
        if host.is_symlink():
            cmd += ["--symlink", os.readlink(host), str(host)]
        elif host.is_dir():
            cmd += ["--ro-bind", str(host), str(host)]
    for name in _ETC:
        if (Path("/etc") / name).exists():
            cmd += ["--ro-bind", f"/etc/{name}", f"/etc/{name}"]
    binds = {Path(p).resolve() for p in (sys.base_prefix, sys.prefix, sys.exec_prefix)}
    for package in _package_dirs():
        if not any(package.is_relative_to(b) for b in binds):
            binds.add(package)  # an editable install: the package's own folders, not the checkout around them
    binds.add(agent_dir)
    for bind in sorted(binds):
        cmd += ["--ro-bind", str(bind), str(bind)]
    for secret in secrets:  # inside a bound folder; a folder that holds the agent's own stays
        if any(secret.is_relative_to(b) for b in binds) and not agent_dir.is_relative_to(secret) and secret.exists():
            cmd += ["--tmpfs", str(secret)] if secret.is_dir() else ["--ro-bind", "/dev/null", str(secret)]
    for key, value in env.items():
        cmd += ["--setenv", key, value]
    return [*cmd, "--remount-ro", "/", "--chdir", "/tmp", "--"]


class _Cgroups:
    """Cgroups for one agent process tree where this machine lets us make them: ``pids.max``
    against fork bombs and a memory limit for the whole tree (cgroup v2, or v1's hierarchies)."""

    def __init__(self, max_pids: int, memory_bytes: int) -> None:
        self.paths: list[Path] = []
        name = f"football-bench-{uuid.uuid4().hex[:12]}"
        for parent, settings in self._parents(str(max_pids), str(memory_bytes)):
            self._make(parent / name, settings)

    def _make(self, path: Path, settings: dict[str, str]) -> None:
        try:
            path.mkdir()
        except OSError:
            return
        self.paths.append(path)
        for key, value in settings.items():
            with contextlib.suppress(OSError):  # a controller this cgroup lacks: the others still hold
                (path / key).write_text(value)

    @staticmethod
    def _parents(max_pids: str, memory_bytes: str) -> Iterator[tuple[Path, dict[str, str]]]:
        """This process's own cgroups, each with the limits to set in a child of it."""
        try:
            lines = Path("/proc/self/cgroup").read_text().splitlines()
        except OSError:
            return
        root = Path("/sys/fs/cgroup")
        for line in lines:
            _, controllers, rel = line.split(":", 2)
            rel = rel.lstrip("/")
            if controllers == "" and (root / "cgroup.controllers").is_file():
                yield root / rel, {"pids.max": max_pids, "memory.max": memory_bytes}
            names = controllers.split(",")
            if "pids" in names:
                yield root / "pids" / rel, {"pids.max": max_pids}
            if "memory" in names:
                yield root / "memory" / rel, {"memory.limit_in_bytes": memory_bytes}

    def procs_files(self) -> list[str]:
        return [str(p / "cgroup.procs") for p in self.paths]

    def kill_and_remove(self) -> None:
        for path in self.paths:
            for _ in range(100):
                try:
                    pids = [int(p) for p in (path / "cgroup.procs").read_text().split()]
                except OSError:
                    pids = []
                for pid in pids:
                    with contextlib.suppress(ProcessLookupError, PermissionError):
                        os.kill(pid, signal.SIGKILL)
                try:
                    path.rmdir()
                    break
                except OSError:
                    time.sleep(0.02)
        self.paths = []


def _limit_resources(limits: Limits, procs_files: list[str]) -> Callable[[], None]:
    cpu_s = math.ceil(limits.time_limit_s * (os.cpu_count() or 1)) + 5

    def apply() -> None:  # runs in the forked child before exec: plain system calls only
        for procs_file in procs_files:
            with open(procs_file, "w") as f:
                f.write(str(os.getpid()))
        memory = limits.memory_limit_mb << 20
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s + 5))
        resource.setrlimit(resource.RLIMIT_NOFILE, (limits.max_open_files, limits.max_open_files))
        resource.setrlimit(resource.RLIMIT_NPROC, (limits.max_processes, limits.max_processes))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))

    return apply


def _clean(text: object) -> str:
    """An agent's text made safe to print: no control characters, bounded length."""
    s = "".join(c if c.isprintable() else " " for c in str(text))
    return s if len(s) <= MAX_MESSAGE_CHARS else s[:MAX_MESSAGE_CHARS] + " [...]"


class AgentProcess:
    """An agent file running in its own process: ``act`` and ``reset`` cross a pipe.

    Use as a context manager; every failure (the agent's error, a broken reply, a limit) raises
    :class:`AgentError` with one message that names the agent file and the limit, after the
    process tree was killed.
    """

    def __init__(
        self,
        path: str | Path,
        spec: TaskSpec,
        *,
        limits: Limits | None = None,
        isolation: str = "auto",
        secrets: Iterable[str | Path | None] = (),
        where: str | None = None,
    ) -> None:
        self.path, self.spec = Path(path), spec
        self.limits = limits or Limits()
        self.where = where or str(path)
        if not self.path.is_file():
            raise AgentError(f"{path}: no such agent file. Give the path of a Python file that defines `class Agent`.")
        self.isolation = resolve_isolation(isolation)
        self.sha256 = hashlib.sha256(self.path.read_bytes()).hexdigest()
        self._secrets = secret_paths(secrets)
        self._proc: subprocess.Popen | None = None
        self._cgroup: _Cgroups | None = None
        self._tmp: str | None = None
        self.name, self.category, self.training_samples = self.path.stem, "unspecified", None

    def __enter__(self) -> AgentProcess:
        self.start()
        return self

    def start(self) -> None:
        """Start the agent process and load the agent; on any failure nothing is left running."""
        try:
            self._start()
        except BaseException:
            self.close()
            raise

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _start(self) -> None:
        folder = _agent_folder(self.path, self._secrets)
        self._tmp = tempfile.mkdtemp(prefix="football-bench-agent-")
        env = _child_env("/tmp" if self.isolation == "sandbox" else self._tmp)
        child_in, self._to_child = os.pipe()
        self._from_child, child_out = os.pipe()
        command = [sys.executable, "-I", "-B", "-m", "football_bench.evaluation.child", str(child_in), str(child_out)]
        if self.isolation == "sandbox":
            command = bwrap_command(folder, self._secrets, self.limits, env) + command
        self._cgroup = _Cgroups(self.limits.max_processes, self.limits.memory_limit_mb << 20)
        self._deadline = time.monotonic() + self.limits.time_limit_s
        try:
            self._proc = subprocess.Popen(
                command,
                pass_fds=(child_in, child_out),
                stdin=subprocess.DEVNULL,
                env=env,
                cwd=self._tmp,
                start_new_session=True,
                preexec_fn=_limit_resources(self.limits, self._cgroup.procs_files()),
            )
        finally:
            os.close(child_in)
            os.close(child_out)
        os.set_blocking(self._to_child, False)
        os.set_blocking(self._from_child, False)
        agent_path = str(self.path.resolve())
        self._request({"where": self.where, "path": agent_path, "spec": self.spec.to_json()}, "importing the file")
        hello = self._reply(wire.MAX_JSON_BYTES, "importing the file and constructing `Agent(spec)`")
        self._check_hello(hello)

    def _check_hello(self, hello: Any) -> None:
        if not isinstance(hello, dict) or hello.get("ok") is not True:
            raise self._failure(hello, "loading the agent")
        name, category, samples = hello.get("name"), hello.get("category"), hello.get("training_samples")
        if not isinstance(name, str) or not isinstance(category, str):
            raise self._fail(f"{self.where}: the agent process answered a malformed greeting.")
        if category not in CATEGORIES:
            raise self._fail(
                f"{self.where}: the agent's category is {_clean(category)[:50]!r}; use one of {', '.join(CATEGORIES)}."
            )
        self.name, self.category = _clean(name)[:200], category
        self.training_samples = samples if isinstance(samples, int) and samples >= 0 else None

    def _budget(self) -> tuple[float, str]:
        batch = time.monotonic() + self.limits.batch_timeout_s
        if batch < self._deadline:
            return batch, f"the time limit per batch of {self.limits.batch_timeout_s:g} s (--batch-timeout)"
        return self._deadline, f"the run's time limit of {self.limits.time_limit_s:g} s (--time-limit)"

    def _request(self, message: dict[str, Any] | np.ndarray, what: str) -> None:
        deadline, limit = self._budget()
        try:
            if isinstance(message, dict):
                wire.send_json(self._to_child, message, deadline)
            else:
                wire.send_array(self._to_child, message, deadline)
        except wire.WireError as exc:
            raise self._wire_failure(exc, what, limit) from None

    def _reply(self, max_bytes: int, what: str) -> dict[str, Any] | np.ndarray:
        deadline, limit = self._budget()
        try:
            return wire.receive(self._from_child, max_bytes, deadline)
        except wire.WireError as exc:
            raise self._wire_failure(exc, what, limit) from None

    def _wire_failure(self, exc: wire.WireError, what: str, limit: str) -> AgentError:
        if isinstance(exc, wire.WireTimeout):
            return self._fail(f"{self.where}: {what} ran past {limit}; the agent was stopped.")
        if isinstance(exc, wire.WireClosed) or self._proc is None or self._proc.poll() is not None:
            return self._died(what)
        return self._fail(f"{self.where}: the agent process broke the pipe protocol ({exc}).")

    def _died(self, what: str) -> AgentError:
        try:
            code = self._proc.wait(timeout=1) if self._proc is not None else None
        except subprocess.TimeoutExpired:
            return self._fail(f"{self.where}: the agent process closed its pipe while {what}; it was stopped.")
        if code is not None and code < 0:
            how = f"was killed by {signal.Signals(-code).name}"
        else:
            how = f"exited with code {code}"
        hint = {
            -signal.SIGXCPU: f"its CPU time limit ({self.limits.time_limit_s:g} s times the cores)",
            -signal.SIGKILL: f"a limit (memory {self.limits.memory_limit_mb} MB, --memory-limit) or the system",
        }.get(code or 0)
        tail = f", probably by {hint}" if hint else ""
        return self._fail(f"{self.where}: the agent process {how} while {what}{tail}.")

    def _failure(self, reply: Any, what: str) -> AgentError:
        if isinstance(reply, dict) and isinstance(reply.get("error"), str):
            message = _clean(reply["error"]).replace(str(self.path.resolve()), self.where)
            if reply.get("memory"):
                message += f" (the agent's memory limit is {self.limits.memory_limit_mb} MB, --memory-limit)"
            return self._fail(message if message.startswith(self.where) else f"{self.where}: {message}")
        return self._fail(f"{self.where}: the agent process sent a malformed answer while {what}.")

    def _fail(self, message: str) -> AgentError:
        self.close()
        return AgentError(message)

    def reset(self, seed: int) -> None:
        self._request({"reset": int(seed)}, "`reset(seed)`")
        reply = self._reply(wire.MAX_JSON_BYTES, "`reset(seed)`")
        if not (isinstance(reply, dict) and reply.get("ok") is True):
            if isinstance(reply, dict) and isinstance(reply.get("error"), str):
                reply = {**reply, "error": f"`reset(seed)` {reply['error']}"}
            raise self._failure(reply, "`reset(seed)`")

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Actions for ``obs`` from the agent process (the caller checks them against the contract)."""
        n = obs.shape[0]
        what = f"`act` on a batch of {n} observations"
        self._request(np.ascontiguousarray(obs, dtype=np.float32), what)
        reply = self._reply(n * self.spec.action_dim * 8 + 1024, what)
        if isinstance(reply, dict):
            raise self._failure(reply, what)
        return reply

    def close(self) -> None:
        """Close the pipes and end the process tree (it gets a second to exit on its own)."""
        proc, self._proc = self._proc, None
        for name in ("_to_child", "_from_child"):
            fd = getattr(self, name, None)
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
                setattr(self, name, None)
        if proc is not None:
            try:
                proc.wait(timeout=1)
            except subprocess.TimeoutExpired:
                pass
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if self._cgroup is not None:  # made before the process: removed even when it never started
            self._cgroup.kill_and_remove()
            self._cgroup = None
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None


def evaluate_file(
    path: str | Path,
    task: str | Task,
    *,
    seed: Seed = PUBLIC,
    engine: str = "fast",
    aero: str = DEFAULT_AERO,
    batch: int = 1000,
    limits: Limits | None = None,
    isolation: str = "auto",
    secrets: Iterable[str | Path | None] = (),
    progress: bool = False,
    on_progress: Callable[[float], None] | None = None,
    where: str | None = None,
    source: str | Path | None = None,
    agent_process: Callable[..., AgentProcess] | None = None,
) -> Result:
    """Evaluate the agent file at ``path`` under SPEC §7 with the agent in its own process.

    Everything random stays here; the result records the isolation it ran under, and as the agent's
    file ``source`` (the file the agent file was made for, e.g. a run's ``policy.pt``; default ``path``)
    with its SHA-256. Raises :class:`AgentError` (one message, the process tree killed) on any failure.
    ``agent_process`` makes the agent process instead of :class:`AgentProcess` (one that acts on many batches
    at once: :class:`football_bench.evaluation.fanout.FannedAgent`, on Ray workers).
    """
    task = get_task(task) if isinstance(task, str) else task
    make = agent_process or AgentProcess
    with make(path, task_spec(task), limits=limits, isolation=isolation, secrets=secrets, where=where) as agent:
        sha256 = agent.sha256 if source is None else hashlib.sha256(Path(source).read_bytes()).hexdigest()
        return evaluate(
            agent,
            task,
            seed=seed,
            engine=engine,
            aero=aero,
            agent_name=agent.name,
            agent_file=path if source is None else source,
            agent_sha256=sha256,
            act_batch=batch,
            progress=progress,
            where=agent.where,
            isolation=agent.isolation,
            on_progress=on_progress,
            act_batches=getattr(agent, "act_batches", None),
        )
