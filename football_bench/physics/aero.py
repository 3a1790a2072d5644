"""The paper's aerodynamic model (eqs. 21-30) as pure functions: the one force law.

The compiled scalar kernels (``*_scalar``) are what both engines call inside their
integrators; the array functions below wrap them for batched use from Python.
All quantities are SI: speeds in m/s, spins in rad/s, forces in N.

Drag and Magnus forces are evaluated in an algebraically equal form that stays finite
as the speed goes to zero (``Sp = r|w|/|v|`` diverges there while both forces vanish):

    F_D = -k (C_d0(v) |v| + b_r r |w|) v            with k = rho pi r^2 / 2
    F_L =  k (1 - vartheta v^2) |v|^2 Sp^beta (w x v) / |w x v|     (0 when |v| = 0 or w x v = 0)
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from football_bench.physics import constants as C
from football_bench.physics.params import N_PACKED, P_DRAG, P_RADIUS, P_RHO, FlightParams
from football_bench.physics.validate import as_vectors

_THETA = C.LIFT_SPEED_COEFF_S2PM2
_BETA = C.LIFT_SPIN_EXPONENT


@nb.njit(cache=True, inline="always")
def drag_coefficient_speed_part(speed_mps: float, p: np.ndarray) -> float:
    """Eq. 30 without its spin term ``b_r Sp``; ``p`` is a packed parameter row."""
    a_c, v_c, v_s = p[P_DRAG], p[P_DRAG + 1], p[P_DRAG + 2]
    b_min, b_max = p[P_DRAG + 3], p[P_DRAG + 4]
    v_min, v_max = p[P_DRAG + 5], p[P_DRAG + 6]
    return (
        (a_c - b_min) / (1.0 + math.exp((speed_mps - v_c) / v_s))
        + b_min
        + (speed_mps - v_min) / (1.0 + math.exp(-(speed_mps - v_min) / v_s)) * (b_max - b_min) / (v_max - v_min)
    )


@nb.njit(cache=True, inline="always")
def aero_force_scalar(
    vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, p: np.ndarray
) -> tuple[float, float, float]:
    """Drag plus Magnus force [N] on a ball with velocity v [m/s] and spin w [rad/s] (world frame)."""
    rho, r = p[P_RHO], p[P_RADIUS]
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    spin = math.sqrt(wx * wx + wy * wy + wz * wz)
    k = 0.5 * rho * math.pi * r * r
    drag = -k * (drag_coefficient_speed_part(speed, p) * speed + p[P_DRAG + 7] * r * spin)
    fx, fy, fz = drag * vx, drag * vy, drag * vz
    cx = wy * vz - wz * vy
    cy = wz * vx - wx * vz
    cz = wx * vy - wy * vx
    cross = math.sqrt(cx * cx + cy * cy + cz * cz)
    if cross > 0.0 and speed > 0.0:
        # (r|w|)^beta |v|^(2-beta) written as |v|^2 Sp^beta: one power instead of two.
        lift = k * (1.0 - _THETA * speed * speed) * speed * speed * (r * spin / speed) ** _BETA / cross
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
