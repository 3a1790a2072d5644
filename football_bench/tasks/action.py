"""The action of every task (SPEC §3): a normalized 6-vector mapped to the ball's take-off
velocity and spin, and back.

    v = 34 (a0, a1, (a2 + 1) / 2) m/s, scaled down to |v| = 34 if longer   (so v_z >= 0)
    w = 62.8 (a3, a4, a5) rad/s,      scaled down to |w| = 62.8 if longer
"""

from __future__ import annotations

from typing import Any

import numpy as np

from football_bench.physics import constants as C
from football_bench.tasks.xp import array_namespace, is_tensor

ACTION_DIM = 6


def _check(name: str, x: np.ndarray, width: int) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != width:
        raise ValueError(f"{name} has shape {np.shape(x)}; expected ({width},) or (n, {width}).")
    bad = ~np.isfinite(arr)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(
            f"{name}[{row}, {col}] is {arr[row, col]}; actions must be finite (values outside [-1, 1] are clipped)."
        )
    return arr


def _cap(vectors: Any, limit: float) -> Any:
    xp = array_namespace(vectors)
    norm = xp.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors * xp.minimum(1.0, limit / xp.maximum(norm, 1e-300))


def cap_speed(vel_mps: np.ndarray) -> np.ndarray:
    """Take-off velocities ``(n, 3)`` [m/s], scaled down to the action space's speed cap where faster."""
    return _cap(vel_mps, C.MAX_SPEED_MPS)


def action_to_kick(action: Any) -> tuple[Any, Any]:
    """Normalized actions ``(n, 6)`` (or one ``(6,)``) to take-off velocity [m/s] and spin [rad/s], each ``(n, 3)``;
    a float64 tensor ``(n, 6)`` gives tensors on its device (unchecked: the training loop's own actions)."""
    xp = array_namespace(action)
    a = xp.clip(action if xp is not np else _check("action", action, ACTION_DIM), -1.0, 1.0)
    vel = C.MAX_SPEED_MPS * xp.column_stack([a[:, 0], a[:, 1], 0.5 * (a[:, 2] + 1.0)])
    spin = C.MAX_SPIN_RADPS * a[:, 3:6]
    return _cap(vel, C.MAX_SPEED_MPS), _cap(spin, C.MAX_SPIN_RADPS)


def kick_to_action(vel_mps: Any, spin_radps: Any) -> Any:
    """The action that gives this kick: the inverse of :func:`action_to_kick` on its range.

    Raises ``ValueError`` for a kick no action gives: speed above 34 m/s, spin above
    62.8 rad/s, or a downward take-off (v_z < 0). Tensors (``action_to_kick``'s) are not checked.
    """
    if is_tensor(vel_mps):
        return _action(vel_mps, spin_radps)
    v = _check("vel_mps", vel_mps, 3)
    w = _check("spin_radps", spin_radps, 3)
    if v.shape[0] != w.shape[0]:
        raise ValueError(f"vel_mps has {v.shape[0]} rows and spin_radps {w.shape[0]}; they must match.")
    tol = 1e-9
    for name, arr, limit in (("vel_mps", v, C.MAX_SPEED_MPS), ("spin_radps", w, C.MAX_SPIN_RADPS)):
        norms = np.linalg.norm(arr, axis=1)
        if np.any(norms > limit * (1 + tol)):
            i = int(np.argmax(norms))
            raise ValueError(f"{name}[{i}] has magnitude {norms[i]:.4g}; the action space reaches {limit}.")
    if np.any(v[:, 2] < -tol):
        raise ValueError(f"vel_mps[{int(np.argmin(v[:, 2]))}, 2] < 0: a ball on the ground cannot be kicked downwards.")
    return _action(v, w)


def _action(v: Any, w: Any) -> Any:
    xp = array_namespace(v)
    a = xp.column_stack([v[:, 0] / C.MAX_SPEED_MPS, v[:, 1] / C.MAX_SPEED_MPS, 2.0 * v[:, 2] / C.MAX_SPEED_MPS - 1.0])
    return xp.clip(xp.column_stack([a, w / C.MAX_SPIN_RADPS]), -1.0, 1.0)


MIRROR_SIGNS = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
"""Multiplies an action to mirror its kick in the plane x = 0: v_x flips, and the spin, an axial vector,
becomes (w_x, -w_y, -w_z)."""


def mirror_actions(actions: Any, rows: Any = None) -> Any:
    """The actions ``(n, 6)`` of the kicks mirrored in the plane x = 0 (their own inverse); with ``rows``
    (a boolean mask, ``(n,)``) only those rows, the others as they are. Keeps a floating dtype. Tensors
    (with a tensor mask) stay on their device, unchecked."""
    if is_tensor(actions):
        import torch

        mirrored = actions * torch.as_tensor(MIRROR_SIGNS, dtype=actions.dtype, device=actions.device)
        return mirrored if rows is None else torch.where(rows[:, None], mirrored, actions)
    arr = np.asarray(actions)
    mirrored = _check("action", arr, ACTION_DIM) * MIRROR_SIGNS
    if rows is not None:
        mirrored = np.where(np.asarray(rows)[:, None], mirrored, arr)
    return mirrored.astype(arr.dtype if np.issubdtype(arr.dtype, np.floating) else np.float64)
