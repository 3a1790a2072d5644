"""What an agent process may use (``docs/security.md``): a module of its own, light enough for
the command line's options."""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """What an agent process may use; each is a command-line option of ``evaluate``, ``validate``,
    ``render`` and ``leaderboard verify``. The defaults leave room for ``agents/planner.py``."""

    time_limit_s: float = 3600.0
    """Wall clock for the whole run: import, construction and every batch (``--time-limit``)."""
    batch_timeout_s: float = 900.0
    """Wall clock for one ``act`` call, and for importing and constructing the agent (``--batch-timeout``)."""
    memory_limit_mb: int = 8192
    """Address space of each agent process, and the memory of its whole tree (``--memory-limit``)."""
    max_processes: int = 256
    """Processes and threads (a pids cgroup where one can be made; RLIMIT_NPROC for non-root users)."""
    max_open_files: int = 256
    tmpfs_mb: int = 512
    """Size of each private writable tmpfs, /tmp and /dev/shm (sandbox only)."""

    def __post_init__(self) -> None:
        for name in ("time_limit_s", "batch_timeout_s", "memory_limit_mb", "max_processes", "max_open_files"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"limit {name} must be a positive number, not {value!r}.")


def add_agent_process_options(parser: argparse.ArgumentParser) -> None:
    """The agent process's isolation and limits as command-line options (docs/security.md)."""
    d = Limits()
    group = parser.add_argument_group("agent process (the agent file runs sandboxed in its own process)")
    group.add_argument(
        "--isolation",
        choices=["auto", "sandbox", "process"],
        default="auto",
        help="sandbox: bubblewrap namespaces; process: a plain child process; auto: the sandbox where it runs",
    )
    group.add_argument(
        "--time-limit",
        type=float,
        default=d.time_limit_s,
        help=f"seconds for the whole run (default {d.time_limit_s:g})",
    )
    group.add_argument(
        "--batch-timeout",
        type=float,
        default=d.batch_timeout_s,
        help=f"seconds for one `act` call or for loading the agent (default {d.batch_timeout_s:g})",
    )
    group.add_argument(
        "--memory-limit", type=int, default=d.memory_limit_mb, help=f"MB of address space (default {d.memory_limit_mb})"
    )


def limits_from_args(args: argparse.Namespace) -> Limits:
    """The limits of the options of ``add_agent_process_options``."""
    return Limits(time_limit_s=args.time_limit, batch_timeout_s=args.batch_timeout, memory_limit_mb=args.memory_limit)
