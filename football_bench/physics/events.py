"""Flight-ending and reported events, located at the interpolated crossing.

Both engines call :func:`scan_step` after every integration step. Between two steps the
trajectory is the cubic Hermite interpolant of the step's end positions and velocities
(fourth-order accurate, like the RK4 step itself), and an event's time is the root of
that cubic, found by bisection to machine precision.
"""

from __future__ import annotations

from enum import IntEnum

import numba as nb
import numpy as np


class Event(IntEnum):
    """Why a flight ended."""

    GROUND = 0  #: centre crossed z = 0 descending
    CEILING = 1  #: centre crossed the ceiling height ascending
    PLANE = 2  #: centre crossed a stopping plane y = c (which one: ``FlightResult.plane``)
    TIMEOUT = 3  #: flight-time cap reached (guards against bugs; never expected)


NO_EVENT = -1
NO_CROSSING = 2.0  # a step fraction past any real one
BISECTIONS = 60
"""Bisection halvings that locate a root: to machine precision in float64."""


@nb.njit(cache=True, inline="always")
def hermite(s: float, h: float, a0: float, da0: float, a1: float, da1: float) -> float:
    """Cubic Hermite value at fraction ``s`` of a step of length ``h``."""
    s2 = s * s
    s3 = s2 * s
    return (2 * s3 - 3 * s2 + 1) * a0 + (s3 - 2 * s2 + s) * h * da0 + (3 * s2 - 2 * s3) * a1 + (s3 - s2) * h * da1


@nb.njit(cache=True, inline="always")
def hermite_rate(s: float, h: float, a0: float, da0: float, a1: float, da1: float) -> float:
    """Time derivative of :func:`hermite`."""
    s2 = s * s
    return (
        (6 * s2 - 6 * s) * a0 + (3 * s2 - 4 * s + 1) * h * da0 + (6 * s - 6 * s2) * a1 + (3 * s2 - 2 * s) * h * da1
    ) / h


@nb.njit(cache=True)
def end_state(s: float, h: float, x0: np.ndarray, x1: np.ndarray, eta: float, out: np.ndarray) -> None:
    """Position, velocity and spin (9 values) at step fraction ``s`` between states ``x0`` and ``x1``.

    Position is the cubic Hermite interpolant, velocity its rate, spin the Hermite
    interpolant of ``dw/dt = -eta w``.
    """
    for j in range(3):
        out[j] = hermite(s, h, x0[j], x0[3 + j], x1[j], x1[3 + j])
        out[3 + j] = hermite_rate(s, h, x0[j], x0[3 + j], x1[j], x1[3 + j])
        out[6 + j] = hermite(s, h, x0[6 + j], -eta * x0[6 + j], x1[6 + j], -eta * x1[6 + j])


@nb.njit(cache=True)
def _rate_root(h: float, a0: float, da0: float, a1: float, da1: float) -> float:
    """Fraction of the step where the interpolant's rate vanishes (rates of opposite sign at the ends)."""
    lo, hi = 0.0, 1.0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        if (hermite_rate(mid, h, a0, da0, a1, da1) > 0.0) == (da0 > 0.0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@nb.njit(cache=True)
def first_crossing(h: float, a0: float, da0: float, a1: float, da1: float, level: float, direction: int) -> float:
    """Step fraction of the interpolant's first crossing of ``level``, or ``NO_CROSSING``.

    ``direction`` +1 counts only upward crossings, -1 only downward ones, 0 both. A crossing
    and return inside one step (an apex above the ceiling, a ball curling back over a plane)
    is found through the interpolant's extremum. A step that starts on the level (a kick from
    the ground) is searched through ``f(s) / s``, whose value at 0 is the initial rate: a
    ball that rises and lands inside the step gets its landing, not its take-off.
    """
    f0 = a0 - level
    from_level = f0 == 0.0
    if from_level:
        f0 = h * da0
    f1 = a1 - level
    if f0 == 0.0:
        moves = f1 != 0.0 and (direction == 0 or (f1 > 0.0) == (direction > 0))
        return 0.0 if moves else NO_CROSSING
    s_hi = 1.0
    if f1 == 0.0 or (f1 > 0.0) == (f0 > 0.0):
        if da0 * da1 >= 0.0:
            return NO_CROSSING
        s_hi = _rate_root(h, a0, da0, a1, da1)
        f1 = hermite(s_hi, h, a0, da0, a1, da1) - level
        if f1 == 0.0 or (f1 > 0.0) == (f0 > 0.0):
            return NO_CROSSING
    if direction != 0 and (f1 > 0.0) != (direction > 0):
        return NO_CROSSING
    lo, hi, f_lo = 0.0, s_hi, f0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        f_mid = hermite(mid, h, a0, da0, a1, da1) - level
        if from_level:
            f_mid /= mid
        if f_mid == 0.0:
            return mid
        if (f_mid > 0.0) == (f_lo > 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@nb.njit(cache=True)
def scan_step(
    t0: float,
    h: float,
    p0: np.ndarray,
    v0: np.ndarray,
    p1: np.ndarray,
    v1: np.ndarray,
    ceiling: float,
    planes: np.ndarray,
    stops: np.ndarray,
    cross_t: np.ndarray,
    cross_p: np.ndarray,
) -> tuple[int, int, float]:
    """Events inside one step from state ``(p0, v0)`` at ``t0`` to ``(p1, v1)`` at ``t0 + h``.

    Returns ``(event, plane, s)``: the earliest ending event (``NO_EVENT`` if none), the
    stopping plane's index (-1 unless ``event == PLANE``) and the step fraction of the end.
    Reported (non-stopping) planes crossed no later than the end are written, first crossing
    only, into ``cross_t`` [s] and ``cross_p`` [m].
    """
    event, plane, s_end = NO_EVENT, -1, NO_CROSSING
    s = first_crossing(h, p0[2], v0[2], p1[2], v1[2], 0.0, -1)
    if s < s_end:
        event, s_end = 0, s
    s = first_crossing(h, p0[2], v0[2], p1[2], v1[2], ceiling, 1)
    if s < s_end:
        event, s_end = 1, s
    for k in range(planes.shape[0]):
        if stops[k]:
            s = first_crossing(h, p0[1], v0[1], p1[1], v1[1], planes[k], 0)
            if s < s_end:
                event, plane, s_end = 2, k, s
    for k in range(planes.shape[0]):
        if not stops[k] and cross_t[k] != cross_t[k]:
            s = first_crossing(h, p0[1], v0[1], p1[1], v1[1], planes[k], 0)
            if s <= s_end and s != NO_CROSSING:
                cross_t[k] = t0 + s * h
                for j in range(3):
                    cross_p[k, j] = hermite(s, h, p0[j], v0[j], p1[j], v1[j])
    return event, plane, s_end
