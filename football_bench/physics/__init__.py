"""The simulator core: the paper's ball model, its uncertainty, and two engines that fly it.

Knows nothing of tasks. Compiled kernels are cached on disk under a directory named by a
hash of this package's sources, so an edited kernel is never served stale from the cache
(numba alone does not notice edits to functions a kernel calls from another module).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def _kernel_cache_dir() -> Path:
    sources = sorted(Path(__file__).parent.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    base = os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "football_bench" / "numba"
    return Path(base) / f"{numba.__version__}-{digest}"


numba.config.CACHE_DIR = str(_kernel_cache_dir())

from football_bench.physics.aero import aero_force, drag_coefficient, lift_coefficient, spin_parameter  # noqa: E402
from football_bench.physics.events import Event  # noqa: E402
from football_bench.physics.fast import FastEngine  # noqa: E402
from football_bench.physics.flight import DEFAULT_TIMESTEP_S, Engine, FlightResult, Kicks, sample_kick_mix  # noqa: E402
from football_bench.physics.mujoco_engine import MujocoEngine  # noqa: E402
from football_bench.physics.params import FlightParams  # noqa: E402

ENGINES: dict[str, type[Engine]] = {"fast": FastEngine, "mujoco": MujocoEngine}


def make_engine(name: str = "fast", **kwargs: object) -> Engine:
    """An engine by name: ``"fast"`` (compiled, for training) or ``"mujoco"`` (the scene simulator)."""
    try:
        return ENGINES[name](**kwargs)  # type: ignore[arg-type]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; choose one of {sorted(ENGINES)}.") from None


__all__ = [
    "DEFAULT_TIMESTEP_S",
    "ENGINES",
    "Engine",
    "Event",
    "FastEngine",
    "FlightParams",
    "FlightResult",
    "Kicks",
    "MujocoEngine",
    "aero_force",
    "drag_coefficient",
    "lift_coefficient",
    "make_engine",
    "sample_kick_mix",
    "spin_parameter",
]
