"""Input checks shared by the physics functions: clear errors that name the bad entry."""

from __future__ import annotations

import numpy as np


def as_vectors(name: str, x: np.ndarray, n: int | None = None) -> np.ndarray:
    """``x`` as a contiguous float64 ``(n, 3)`` array, or a ``ValueError`` naming what is wrong."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        want = "(n, 3)" if n is None else f"({n}, 3)"
        raise ValueError(f"{name} has shape {arr.shape}; expected {want}.")
    bad = ~np.isfinite(arr)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(f"{name}[{row}, {col}] is {arr[row, col]}; every entry must be finite.")
    return np.ascontiguousarray(arr)
