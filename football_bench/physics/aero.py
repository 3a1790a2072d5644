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

That is the default model, ``pan2022``. Two more from the literature (:data:`AERO_MODELS`, each with
its source, coefficients and stated validity) can be chosen per engine (``aero=``): ``kl2018`` (the
same drag, the drag fit's authors' own lift law) and ``goff2010`` (measured Teamgeist drag, with and
without spin). Their coefficient laws take the array library's ``exp`` and ``where`` like the drag law
above; their forces are F_D = -k C_D |v| v and F_L = k C_L |v|^2 (w x v) / |w x v|.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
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


@dataclass(frozen=True)
class AeroModel:
    """A named aerodynamic model: what the engines fly with ``aero=name``."""

    name: str
    source: str
    drag: str
    lift: str
    validity: str


AERO_MODELS: tuple[AeroModel, ...] = (
    AeroModel(
        "pan2022",
        "the benchmark's paper (eqs. 21-30; drag fit of Kiratidis & Leinweber 2018, Table 2)",
        "C_D = C_d0(v) + b_r Sp, eq. 30, one fit per ball type (Table 2)",
        "C_L = (1 - 2.5e-4 v^2) Sp^0.83, eq. 29",
        "the paper's kicks: v <= 34 m/s, |w| <= 62.8 rad/s; C_L > 0 below 63 m/s",
    ),
    AeroModel(
        "kl2018",
        "Kiratidis & Leinweber 2018, Eur. J. Phys. (arXiv 1710.02784), eqs. 5-9",
        "as pan2022 (their eqs. 5-7, Table 1)",
        "C_L = 1.15 Sp^0.83 (C_D0 - min(C_D, C_D0)) / (C_D0 - C_D^ref), eq. 9: C_D0 the ball's drag at Re = 0, "
        "C_D^ref its drag at Re = 333793 (nu = 1.5e-5 m^2/s), Sp = 0.19",
        "drag fits 0-35 m/s; lift fit anchored at Sp 0.06-0.31 (Teamgeist data); lift falls to 0 below the drag crisis",
    ),
    AeroModel(
        "goff2010",
        "Goff & Carre 2010, Eur. J. Phys. 31, 775 (Teamgeist drag); lift of Kiratidis & Leinweber 2018, eq. 8",
        "C_D = 0.155 + 0.346 / (1 + exp((v - 12.19) / 1.309)); "
        "C_D = 0.4127 Sp^0.3056 where Sp > 0.05 and v > 12.19 m/s",
        "C_L = 1.15 Sp^0.83 (eq. 8: the fit to Teamgeist lift data, the ball of the drag fit)",
        "Teamgeist only (every ball type flies alike); spin law Sp > 0.05, v > 12.19 m/s; lift fit Sp 0.06-0.31",
    ),
)
"""The aerodynamic models, by code (their index): ``pan2022`` (0, the default, the official results' model)."""
AERO_NAMES: tuple[str, ...] = tuple(m.name for m in AERO_MODELS)
DEFAULT_AERO = "pan2022"
PAN2022, KL2018, GOFF2010 = range(len(AERO_MODELS))


def aero_code(name: str) -> int:
    """The code the compiled kernels branch on for model ``name``, or a ``ValueError`` naming the choices."""
    if name not in AERO_NAMES:
        raise ValueError(f"unknown aerodynamic model {name!r}; choose one of {', '.join(AERO_NAMES)}.")
    return AERO_NAMES.index(name)


def fitted_lift_coefficient(sp: Any) -> Any:
    """C_L^fit = 1.15 Sp^0.83 (Kiratidis & Leinweber 2018, eq. 8) [-]."""
    return C.KL2018_LIFT_ALPHA * sp**C.KL2018_LIFT_BETA


def kl2018_lift_coefficient_law(
    cd_speed_part: Callable[[Any, Any], Any], fitted_cl: Callable[[Any], Any], where: Callable[..., Any]
) -> Callable[[Any, Any, Any], Any]:
    """Eq. 9 of Kiratidis & Leinweber 2018, ``f(speed_mps, sp, p)``: eq. 8 (``fitted_cl``) scaled by how far the
    ball's drag lies below its laminar (Re = 0) value, relative to the reference point; 0 below the drag crisis.
    ``cd_speed_part`` is :func:`drag_coefficient_speed_part_law` for the same array library."""

    def kl2018_lift_coefficient(speed_mps: Any, sp: Any, p: Any) -> Any:
        b_r = p[P_DRAG + 7]
        laminar = cd_speed_part(0.0 * speed_mps, p)
        ref_speed_mps = C.KL2018_REF_REYNOLDS * C.AIR_KINEMATIC_VISCOSITY_M2PS / (2.0 * p[P_RADIUS])
        ref = cd_speed_part(ref_speed_mps, p) + b_r * C.KL2018_REF_SPIN_PARAMETER
        cd = cd_speed_part(speed_mps, p) + b_r * sp
        return fitted_cl(sp) * (laminar - where(cd < laminar, cd, laminar)) / (laminar - ref)

    return kl2018_lift_coefficient


def goff2010_drag_coefficient_law(exp: Callable[[Any], Any], where: Callable[..., Any]) -> Callable[[Any, Any], Any]:
    """Goff & Carre 2010's Teamgeist drag, ``f(speed_mps, sp)``: the spin law where it holds, else the no-spin fit."""

    def goff2010_drag_coefficient(speed_mps: Any, sp: Any) -> Any:
        no_spin = C.GOFF2010_CD_LOW + C.GOFF2010_CD_STEP / (
            1.0 + exp((speed_mps - C.GOFF2010_CD_SPEED_MPS) / C.GOFF2010_CD_WIDTH_MPS)
        )
        spinning = (speed_mps > C.GOFF2010_CD_SPEED_MPS) & (sp > C.GOFF2010_SPIN_CD_MIN_SP)
        return where(spinning, C.GOFF2010_SPIN_CD_SCALE * sp**C.GOFF2010_SPIN_CD_EXPONENT, no_spin)

    return goff2010_drag_coefficient


def _select(condition: bool, a: float, b: float) -> float:
    return a if condition else b


_jit = nb.njit(cache=True, inline="always")
drag_coefficient_speed_part = _jit(drag_coefficient_speed_part_law(math.exp))
_area_factor, _drag_gain, _lift_gain = _jit(area_factor), _jit(drag_gain), _jit(lift_gain)
_where = _jit(_select)
_fitted_lift_coefficient = _jit(fitted_lift_coefficient)
_kl2018_lift_coefficient = _jit(
    kl2018_lift_coefficient_law(drag_coefficient_speed_part, _fitted_lift_coefficient, _where)
)
_goff2010_drag_coefficient = _jit(goff2010_drag_coefficient_law(math.exp, _where))


@nb.njit(cache=True, inline="always")
def aero_force_scalar(
    vx: float, vy: float, vz: float, wx: float, wy: float, wz: float, p: np.ndarray, aero: int
) -> tuple[float, float, float]:
    """Drag plus Magnus force [N] on a ball with velocity v [m/s] and spin w [rad/s] (world frame),
    under aerodynamic model ``aero`` (a code of :data:`AERO_MODELS`)."""
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    spin = math.sqrt(wx * wx + wy * wy + wz * wz)
    k = _area_factor(p)
    if aero == GOFF2010:
        sp = p[P_RADIUS] * spin / speed if speed > 0.0 else 0.0
        drag = -k * _goff2010_drag_coefficient(speed, sp) * speed
    else:
        drag = _drag_gain(k, speed, spin, drag_coefficient_speed_part(speed, p), p)
    fx, fy, fz = drag * vx, drag * vy, drag * vz
    cx = wy * vz - wz * vy
    cy = wz * vx - wx * vz
    cz = wx * vy - wy * vx
    cross = math.sqrt(cx * cx + cy * cy + cz * cz)
    if cross > 0.0 and speed > 0.0:
        if aero == PAN2022:
            lift = _lift_gain(k, speed, spin, cross, p)
        else:
            sp = p[P_RADIUS] * spin / speed
            cl = _kl2018_lift_coefficient(speed, sp, p) if aero == KL2018 else _fitted_lift_coefficient(sp)
            lift = k * speed * speed * cl / cross
        fx += lift * cx
        fy += lift * cy
        fz += lift * cz
    return fx, fy, fz


@nb.njit(cache=True)
def _aero_force_rows(vel: np.ndarray, omega: np.ndarray, packed: np.ndarray, aero: int, out: np.ndarray) -> None:
    for i in range(vel.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = aero_force_scalar(
            vel[i, 0], vel[i, 1], vel[i, 2], omega[i, 0], omega[i, 1], omega[i, 2], packed[i], aero
        )


def aero_force(
    vel_mps: np.ndarray, omega_radps: np.ndarray, params: FlightParams, aero: str = DEFAULT_AERO
) -> np.ndarray:
    """Drag plus Magnus force [N], shape ``(n, 3)``, for ``n`` balls (world frame) under model ``aero``."""
    vel = as_vectors("vel_mps", vel_mps)
    omega = as_vectors("omega_radps", omega_radps, vel.shape[0])
    if len(params) != vel.shape[0]:
        raise ValueError(f"params has {len(params)} flights; expected {vel.shape[0]}.")
    code = aero_code(aero)
    out = np.empty_like(vel)
    _aero_force_rows(vel, omega, params.packed(), code, out)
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
