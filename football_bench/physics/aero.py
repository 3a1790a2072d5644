"""The paper's aerodynamic model (eqs. 21-30) as pure functions: the one force law.

The coefficient and gain formulas are written once, as plain arithmetic over packed
parameters (``*_law`` takes the array library's exponential): numba compiles them into the
scalar kernel (``aero_force_scalar``) that the fast and MuJoCo engines call inside their
integrators, and the torch engine evaluates the same functions on tensors. The array
functions at the end wrap the kernels for batched use from Python.
All quantities are SI: speeds in m/s, spins in rad/s, forces in N.

Drag and Magnus forces are evaluated in an algebraically equal form that stays finite
as the speed goes to zero (``Sp = r|w|/|v|`` diverges there while both forces vanish):

    F_D = -k (C_d0(v) |v| + b_r r |w|) v            with k = rho pi r^2 / 2
    F_L =  k (1 - vartheta v^2) |v|^2 Sp^beta (w x v) / |w x v|     (0 when |v| = 0 or w x v = 0)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

from football_bench.physics import constants as C
from football_bench.physics.params import N_PACKED, P_DRAG, P_RADIUS, P_RHO, FlightParams
from football_bench.physics.validate import as_vectors

_THETA = C.LIFT_SPEED_COEFF_S2PM2
_BETA = C.LIFT_SPIN_EXPONENT


def drag_coefficient_speed_part_law(exp: Callable[[Any], Any]) -> Callable[[Any, Any], Any]:
    """Eq. 30 without its spin term ``b_r Sp``, for any array library whose exponential is ``exp``.

    The returned ``f(speed_mps, p)`` reads the packed parameters as ``p[P_DRAG + j]``: one
    packed row of scalars here, rows of ``(N_PACKED, n)`` tensors in the torch engine.
    """

    def drag_coefficient_speed_part(speed_mps: Any, p: Any) -> Any:
        a_c, v_c, v_s = p[P_DRAG], p[P_DRAG + 1], p[P_DRAG + 2]
        b_min, b_max = p[P_DRAG + 3], p[P_DRAG + 4]
        v_min, v_max = p[P_DRAG + 5], p[P_DRAG + 6]
        return (
            (a_c - b_min) / (1.0 + exp((speed_mps - v_c) / v_s))
            + b_min
            + (speed_mps - v_min) / (1.0 + exp(-(speed_mps - v_min) / v_s)) * (b_max - b_min) / (v_max - v_min)
        )

    return drag_coefficient_speed_part


def area_factor(p: Any) -> Any:
    """k = rho pi r^2 / 2 [kg/m] of packed parameters ``p``."""
    return 0.5 * p[P_RHO] * math.pi * p[P_RADIUS] * p[P_RADIUS]


def drag_gain(k: Any, speed_mps: Any, spin_radps: Any, cd_speed_part: Any, p: Any) -> Any:
    """g with F_D = g v [kg/s]: -k (C_d0(v) |v| + b_r r |w|)."""
    return -k * (cd_speed_part * speed_mps + p[P_DRAG + 7] * p[P_RADIUS] * spin_radps)


def lift_gain(k: Any, speed_mps: Any, spin_radps: Any, cross_norm: Any, p: Any) -> Any:
    """g with F_L = g (w x v) [kg/m]; only for ``|v| > 0`` and ``|w x v| > 0``."""
    # (r|w|)^beta |v|^(2-beta) written as |v|^2 Sp^beta: one power instead of two.
    return (
        k
        * (1.0 - _THETA * speed_mps * speed_mps)
        * speed_mps
        * speed_mps
        * (p[P_RADIUS] * spin_radps / speed_mps) ** _BETA
        / cross_norm
    )


_jit = nb.njit(cache=True, inline="always")
drag_coefficient_speed_part = _jit(drag_coefficient_speed_part_law(math.exp))
_area_factor, _drag_gain, _lift_gain = _jit(area_factor), _jit(drag_gain), _jit(lift_gain)


@nb.njit(cache=True, inline="always")
def aero_force_scalar(
    vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, p: np.ndarray
) -> tuple[float, float, float]:
    """Drag plus Magnus force [N] on a ball with velocity v [m/s] and spin w [rad/s] (world frame)."""
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    spin = math.sqrt(wx * wx + wy * wy + wz * wz)
    k = _area_factor(p)
    drag = _drag_gain(k, speed, spin, drag_coefficient_speed_part(speed, p), p)
    fx, fy, fz = drag * vx, drag * vy, drag * vz
    cx = wy * vz - wz * vy
    cy = wz * vx - wx * vz
    cz = wx * vy - wy * vx
    cross = math.sqrt(cx * cx + cy * cy + cz * cz)
    if cross > 0.0 and speed > 0.0:
        lift = _lift_gain(k, speed, spin, cross, p)
        fx += lift * cx
        fy += lift * cy
        fz += lift * cz
    return fx, fy, fz


@nb.njit(cache=True)
def _aero_force_rows(vel: np.ndarray, omega: np.ndarray, packed: np.ndarray, out: np.ndarray) -> None:
    for i in range(vel.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = aero_force_scalar(
            vel[i, 0], vel[i, 1], vel[i, 2], omega[i, 0], omega[i, 1], omega[i, 2], packed[i]
        )


def aero_force(vel_mps: np.ndarray, omega_radps: np.ndarray, params: FlightParams) -> np.ndarray:
    """Drag plus Magnus force [N], shape ``(n, 3)``, for ``n`` balls (world frame)."""
    vel = as_vectors("vel_mps", vel_mps)
    omega = as_vectors("omega_radps", omega_radps, vel.shape[0])
    if len(params) != vel.shape[0]:
        raise ValueError(f"params has {len(params)} flights; expected {vel.shape[0]}.")
    out = np.empty_like(vel)
    _aero_force_rows(vel, omega, params.packed(), out)
    return out


def spin_parameter(speed_mps: np.ndarray, spin_radps: np.ndarray, radius_m: np.ndarray) -> np.ndarray:
    """Sp = r |w| / |v| [-]."""
    return np.asarray(radius_m) * np.asarray(spin_radps) / np.asarray(speed_mps)


@nb.njit(cache=True)
def _drag_coefficient_rows(speed: np.ndarray, sp: np.ndarray, packed: np.ndarray, out: np.ndarray) -> None:
    for i in range(speed.shape[0]):
        out[i] = drag_coefficient_speed_part(speed[i], packed[i]) + packed[i, P_DRAG + 7] * sp[i]


def drag_coefficient(speed_mps: np.ndarray, spin_param: np.ndarray, ball_type: np.ndarray) -> np.ndarray:
    """Eq. 30, C_d(v, Sp), for Table 2 ball rows ``ball_type``; broadcasts its arguments."""
    speed, sp, types = np.broadcast_arrays(
        np.asarray(speed_mps, dtype=np.float64),
        np.asarray(spin_param, dtype=np.float64),
        np.asarray(ball_type, dtype=np.int64),
    )
    packed = np.zeros((speed.size, N_PACKED))
    packed[:, P_DRAG:] = C.DRAG_COEFFS[types.ravel()]
    out = np.empty(speed.size)
    _drag_coefficient_rows(np.ascontiguousarray(speed.ravel()), np.ascontiguousarray(sp.ravel()), packed, out)
    return out.reshape(speed.shape)


def lift_coefficient(speed_mps: np.ndarray, spin_param: np.ndarray) -> np.ndarray:
    """Eq. 29, C_L = (1 - vartheta v^2) Sp^beta."""
    v = np.asarray(speed_mps, dtype=np.float64)
    return (1.0 - _THETA * v * v) * np.asarray(spin_param, dtype=np.float64) ** _BETA
