"""The simulator core: the paper's ball model, its uncertainty, and the engines that fly it.

Knows nothing of tasks. Compiled kernels are cached on disk under a directory named by a
hash of this package's sources, so an edited kernel is never served stale from the cache
(numba alone does not notice edits to functions a kernel calls from another module).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path

import numba

_NO_KERNELS = {"torch_engine.py"}
"""Sources that no compiled kernel reads: editing them must not invalidate the cache."""


def _kernel_cache_dir() -> Path:
    sources = sorted(p for p in Path(__file__).parent.glob("*.py") if p.name not in _NO_KERNELS)
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources)).hexdigest()[:16]
    base = os.environ.get("NUMBA_CACHE_DIR") or Path.home() / ".cache" / "football_bench" / "numba"
    return Path(base) / f"{numba.__version__}-{digest}"


numba.config.CACHE_DIR = str(_kernel_cache_dir())

from football_bench.physics.aero import (  # noqa: E402
    AERO_MODELS,
    AERO_NAMES,
    DEFAULT_AERO,
    AeroModel,
    aero_force,
    drag_coefficient,
    lift_coefficient,
    spin_parameter,
)
from football_bench.physics.events import Event  # noqa: E402
from football_bench.physics.fast import FastEngine  # noqa: E402
from football_bench.physics.flight import DEFAULT_TIMESTEP_S, Engine, FlightResult, Kicks, sample_kick_mix  # noqa: E402
from football_bench.physics.mujoco_engine import MujocoEngine  # noqa: E402
from football_bench.physics.params import FlightParams  # noqa: E402


def _torch_engine() -> type[Engine]:
    """The torch engine's class, imported only when asked for: torch is optional (the ``rl`` extra)."""
    try:
        from football_bench.physics.torch_engine import TorchEngine
    except ImportError as exc:
        raise ImportError(f"the torch engine needs torch ({exc}); install football-bench[rl].") from exc
    return TorchEngine


ENGINES: dict[str, Callable[[], type[Engine]]] = {
    "fast": lambda: FastEngine,
    "mujoco": lambda: MujocoEngine,
    "torch": _torch_engine,
}
"""Engine classes by name, each behind a loader so that only the one asked for is imported."""


def make_engine(name: str = "fast", scene_xml: Path | None = None, **kwargs: object) -> Engine:
    """An engine by name: ``"fast"`` (compiled, for training), ``"mujoco"`` (the scene simulator)
    or ``"torch"`` (batched tensors on any device: ``device=``, ``dtype=``). ``scene_xml`` goes to
    an engine that flies in a scene (``Engine.in_scene``); the others need none and ignore it. ``aero=`` picks
    the aerodynamic model (:data:`AERO_MODELS`; default ``"pan2022"``, the paper's)."""
    if name not in ENGINES:
        raise ValueError(f"unknown engine {name!r}; choose one of {sorted(ENGINES)}.")
    cls = ENGINES[name]()
    if scene_xml is not None and cls.in_scene:
        kwargs["scene_xml"] = scene_xml
    return cls(**kwargs)  # type: ignore[arg-type]


__all__ = [
    "AERO_MODELS",
    "AERO_NAMES",
    "DEFAULT_AERO",
    "DEFAULT_TIMESTEP_S",
    "ENGINES",
    "AeroModel",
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
