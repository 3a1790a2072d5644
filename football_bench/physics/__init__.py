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
