"""Ray, the optional engine that spreads work over a cluster (``--backend ray``): one home for
connecting to it and for the child processes its tasks start.

Ray is an extra (``pip install 'football-bench[ray]'``); nothing imports it until a ``--backend
ray`` command runs. Without ``--address`` a local Ray starts on this machine's cores; with
``--address auto`` (a node started by ``ray start``) or ``ray://HOST:PORT`` (Ray Client) the
work goes to that cluster.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import importlib.util
import os
import signal
import subprocess
import sys
import time
import urllib.parse
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

BACKENDS = ("local", "ray")
FANNED_BATCH = 25
"""``evaluate --backend ray``'s default batch: the 1,000 test states make 40 batches to spread over the workers."""
THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
_PR_SET_PDEATHSIG = 1


def add_backend_options(parser: argparse.ArgumentParser, what: str) -> None:
    """``--backend`` and ``--address`` of a command whose work can spread over Ray (``what``: how)."""
    parser.add_argument(
        "--backend", choices=BACKENDS, default="local", help=f"local (default) or ray: {what} (pip install '.[ray]')"
    )
    parser.add_argument(
        "--address",
        help="with --backend ray: auto (the node's cluster, `ray start`) or ray://HOST:PORT; default: a local Ray",
    )


def check_backend(backend: str, address: str | None) -> None:
    """``--address`` only with ``--backend ray``."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}.")
    if address is not None and backend != "ray":
        raise ValueError("--address names a Ray cluster: add --backend ray.")


def require_ray() -> Any:
    """The ``ray`` module, or a ``ValueError`` that says how to install it."""
    if importlib.util.find_spec("ray") is None:
        raise ValueError("--backend ray needs Ray: pip install 'football-bench[ray]'.")
    import ray

    return ray


def storage_path(storage: str) -> Path:
    """The folder of ``--storage``: a path or a ``file://`` URI, mounted at the same place on every node
    (NFS, a Kubernetes volume, a bucket through gcsfuse or s3fs); other schemes are refused."""
    scheme, sep, _ = storage.partition("://")
    if not sep:
        return Path(storage).absolute()
    if scheme != "file":
        raise ValueError(
            f"--storage {storage}: runs are written to a folder every Ray node mounts; mount the {scheme} bucket "
            "(e.g. s3fs, gcsfuse, a Kubernetes volume) and give its path, or a file:// URI."
        )
    return Path(urllib.parse.unquote(urllib.parse.urlparse(storage).path))


def thread_env(threads: int) -> dict[str, str]:
    """This process's environment with ``threads`` threads for every numerical library: the same
    figure on either backend gives the same floating-point sums, hence the same runs."""
    return {**os.environ, **dict.fromkeys(THREAD_ENV, str(max(1, threads)))}


@contextlib.contextmanager
def connected(address: str | None) -> Iterator[Any]:
    """Ray, connected: to ``address`` (``auto``, ``ray://HOST:PORT``), to the Ray this process already
    joined, or to a local Ray started on this machine's cores (stopped again on leaving)."""
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
    began = time.perf_counter()
    try:
        ray.init(address=address, include_dashboard=False, logging_level="WARNING", log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        where = f"the Ray cluster at {address}" if address else "a local Ray"
        raise ValueError(f"could not start or reach {where}: {exc}") from None
    cpus = ray.cluster_resources().get("CPU", 0)
    took = time.perf_counter() - began
    print(f"[ray] connected to {address or 'a local Ray'} ({cpus:.0f} CPUs) in {took:.1f} s", file=sys.stderr)
    try:
        yield ray
    finally:
        ray.shutdown()


def worker_count(ray: Any, asked: int | None) -> int:
    """``asked`` workers, or one per CPU of the connected Ray cluster."""
    return asked or max(1, int(ray.cluster_resources().get("CPU", 1)))


def _die_with_parent() -> Callable[[], None]:
    libc = ctypes.CDLL(None, use_errno=True)  # loaded before the fork: the child only makes the call

    def apply() -> None:
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)

    return apply


def run_child(
    command: list[str], *, log_path: os.PathLike[str] | str, env: dict[str, str], cwd: str
) -> tuple[int, Any]:
    """Run ``command`` with its output appended to ``log_path``, killed with the process that started
    it (a Ray worker killed outright takes its run with it, and the retry starts from the checkpoint).
    Returns the exit code and the child's resource usage; a ``KeyboardInterrupt`` (``ray.cancel``)
    first stops the child with SIGTERM."""
    with open(log_path, "a") as log:
        proc = subprocess.Popen(command, stdout=log, stderr=log, env=env, cwd=cwd, preexec_fn=_die_with_parent())
    try:
        _, status, rusage = os.wait4(proc.pid, 0)
    except KeyboardInterrupt:
        proc.terminate()
        proc.wait()
        raise
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: the Popen must not wait again
    return proc.returncode, rusage
