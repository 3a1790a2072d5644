"""The fast engine: the paper's model flown by a compiled, parallel RK4, one flight per thread.

Same force law (:func:`~football_bench.physics.aero.aero_force_scalar`), same step and the
same event logic (:func:`~football_bench.physics.events.scan_step`) as the MuJoCo engine.
Numba caches the compiled code on disk, so only the first process ever pays compile time.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from football_bench.physics import constants as C
from football_bench.physics.aero import aero_force_scalar
from football_bench.physics.events import NO_EVENT, Event, end_state, scan_step
from football_bench.physics.flight import Engine, FlightResult, Kicks, empty_result
from football_bench.physics.params import P_MASS
from football_bench.physics.refine import TICKS_PER_STEP, swings

_G = C.GRAVITY_MPS2
_ETA = C.SPIN_DECAY_PER_S
_TIMEOUT = int(Event.TIMEOUT)


@nb.njit(cache=True, inline="always")
def _deriv(x: np.ndarray, p: np.ndarray, aero: int, out: np.ndarray) -> None:
    """d/dt of the state (position, velocity, spin) under eqs. 21-26 with aerodynamic model ``aero``."""
    fx, fy, fz = aero_force_scalar(x[3], x[4], x[5], x[6], x[7], x[8], p, aero)
    m = p[P_MASS]
    out[0], out[1], out[2] = x[3], x[4], x[5]
    out[3], out[4], out[5] = fx / m, fy / m, fz / m - _G
    out[6], out[7], out[8] = -_ETA * x[6], -_ETA * x[7], -_ETA * x[8]


@nb.njit(cache=True)
def _rk4(x: np.ndarray, p: np.ndarray, aero: int, h: float, out: np.ndarray, work: np.ndarray) -> None:
    """One classical RK4 step of length ``h`` from ``x`` into ``out``; ``work`` is (5, 9) scratch."""
    k1, k2, k3, k4, xs = work[0], work[1], work[2], work[3], work[4]
    _deriv(x, p, aero, k1)
    for j in range(9):
        xs[j] = x[j] + 0.5 * h * k1[j]
    _deriv(xs, p, aero, k2)
    for j in range(9):
        xs[j] = x[j] + 0.5 * h * k2[j]
    _deriv(xs, p, aero, k3)
    for j in range(9):
        xs[j] = x[j] + h * k3[j]
    _deriv(xs, p, aero, k4)
    for j in range(9):
        out[j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@nb.njit(cache=True)
def _fly_one(
    x: np.ndarray,
    p: np.ndarray,
    aero: int,
    h: float,
    max_steps: int,
    ceiling: float,
    planes: np.ndarray,
    stops: np.ndarray,
    cross_t: np.ndarray,
    cross_p: np.ndarray,
    end_x: np.ndarray,
    track: np.ndarray,
) -> tuple[int, int, float, int]:
    """Fly state ``x`` (modified in place) to its end; returns (event, plane, t_f, samples)."""
    x1 = np.empty(9)
    work = np.empty((5, 9))
    w0x, w0y, w0z = x[6], x[7], x[8]
    recording = track.shape[0] > 0
    if recording:
        track[0, 0], track[0, 1], track[0, 2], track[0, 3] = 0.0, x[0], x[1], x[2]
    for step in range(max_steps):
        done_ticks, ticks = 0, TICKS_PER_STEP
        while done_ticks < TICKS_PER_STEP:
            ticks = min(ticks, TICKS_PER_STEP - done_ticks)
            hs = h * ticks / TICKS_PER_STEP
            _rk4(x, p, aero, hs, x1, work)
            if ticks > 1 and swings(w0x, w0y, w0z, x[3], x[4], x[5], x1[3], x1[4], x1[5]):
                ticks //= 2
                continue
            t0 = step * h + h * done_ticks / TICKS_PER_STEP
            event, plane, s = scan_step(
                t0, hs, x[0:3], x[3:6], x1[0:3], x1[3:6], ceiling, planes, stops, cross_t, cross_p
            )
            if event != NO_EVENT:
                end_state(s, hs, x, x1, _ETA, end_x)
                if recording:
                    track[step + 1, 0] = t0 + s * hs
                    track[step + 1, 1:4] = end_x[0:3]
                return event, plane, t0 + s * hs, step + 2
            x[:] = x1
            done_ticks += ticks
            ticks *= 2
        if recording:
            track[step + 1, 0] = (step + 1) * h
            track[step + 1, 1:4] = x[0:3]
    end_x[:] = x
    return _TIMEOUT, -1, max_steps * h, max_steps + 1


@nb.njit(cache=True, parallel=True)
def _fly_all(
    state0: np.ndarray,
    packed: np.ndarray,
    aero: int,
    h: float,
    max_steps: int,
    ceiling: float,
    planes: np.ndarray,
    stops: np.ndarray,
    event: np.ndarray,
    plane: np.ndarray,
    t_f: np.ndarray,
    end_x: np.ndarray,
    cross_t: np.ndarray,
    cross_p: np.ndarray,
    tracks: np.ndarray,
    lengths: np.ndarray,
) -> None:
    for i in nb.prange(state0.shape[0]):
        x = state0[i].copy()
        ev, pl, tf, length = _fly_one(
            x, packed[i], aero, h, max_steps, ceiling, planes[i], stops, cross_t[i], cross_p[i], end_x[i], tracks[i]
        )
        event[i], plane[i], t_f[i], lengths[i] = ev, pl, tf, length


class FastEngine(Engine):
    """Compiled RK4 over all flights in parallel (numba); for training throughput."""

    name = "fast"

    def fly_kicks(self, kicks: Kicks, record: bool = False) -> FlightResult:
        n, n_planes = len(kicks), kicks.plane_stops.size
        out = empty_result(n, n_planes)
        state0 = np.concatenate([kicks.pos0_m, kicks.vel0_mps, kicks.omega0_radps], axis=1)
        tracks = np.zeros((n, self.max_steps + 2, 4) if record else (n, 0, 4))
        lengths = np.zeros(n, dtype=np.int64)
        _fly_all(
            state0,
            kicks.params.packed(),
            self.aero_code,
            self.timestep_s,
            self.max_steps,
            self.ceiling_m,
            kicks.planes_y_m,
            kicks.plane_stops,
            out.event,
            out.plane,
            out.t_f_s,
            out.end_state,
            out.cross_t_s,
            out.cross_pos_m,
            tracks,
            lengths,
        )
        if not record:
            return out
        return out.with_trajectories([tracks[i, : lengths[i]].copy() for i in range(n)])
