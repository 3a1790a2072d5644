"""Step refinement where the paper's Magnus force is not smooth.

The lift direction ``(w x v) / |w x v|`` turns through 180 degrees when the velocity passes
the spin axis, while its magnitude stays finite: the force law has a kink there, and a
fixed RK4 step across it loses its fourth order. Both engines test every step with
:func:`swings` and redo a step whose lift direction turned by more than ``SWING_RAD`` as two
halves, recursively, down to ``1 / TICKS_PER_STEP`` of a step (then grow back by doubling):
the sub-steps shrink to the width of the kink, however sharp. The spin axis is the take-off
one: spin decays in magnitude only, so its world direction never changes.
"""

from __future__ import annotations

import math

import numba as nb

SWING_RAD: float = 0.5
TICKS_PER_STEP: int = 256
"""Sub-steps are whole powers of two of ``step / TICKS_PER_STEP`` (exact time bookkeeping)."""
_COS_SWING = math.cos(SWING_RAD)


@nb.njit(cache=True, inline="always")
def swings(wx: float, wy: float, wz: float, ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> bool:
    """Whether ``w x v`` turns by more than ``SWING_RAD`` between velocities ``a`` and ``b``."""
    c1x, c1y, c1z = wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax
    c2x, c2y, c2z = wy * bz - wz * by, wz * bx - wx * bz, wx * by - wy * bx
    n1 = c1x * c1x + c1y * c1y + c1z * c1z
    n2 = c2x * c2x + c2y * c2y + c2z * c2z
    if n1 == 0.0 or n2 == 0.0:
        return n1 != n2
    return c1x * c2x + c1y * c2y + c1z * c2z < _COS_SWING * math.sqrt(n1 * n2)
