"""Physical constants of the paper's football model (SI units), in one place.

Sources: SPEC §2, the paper's eqs. 21-30 and Tables 2-3.
"""

from __future__ import annotations

import numpy as np

GRAVITY_MPS2: float = 9.81
"""Gravitational acceleration along -z [m/s^2]."""

SPIN_DECAY_PER_S: float = 0.05
"""eta in dw/dt = -eta * w [1/s]."""

LIFT_SPEED_COEFF_S2PM2: float = 2.5e-4
"""vartheta in C_L = (1 - vartheta v^2) Sp^beta [s^2/m^2] (eq. 29)."""

LIFT_SPIN_EXPONENT: float = 0.83
"""beta in C_L = (1 - vartheta v^2) Sp^beta (eq. 29)."""

SHELL_INERTIA_FACTOR: float = 2.0 / 3.0
"""Moment of inertia of a thin spherical shell: I = 2/3 m r^2."""

GROUND_Z_M: float = 0.0
CEILING_Z_M: float = 12.0
FLIGHT_TIME_CAP_S: float = 10.0
"""Guard against runaway flights; no kick of the action space reaches it."""

MAX_SPEED_MPS: float = 34.0
MAX_SPIN_RADPS: float = 62.8

BALL_NAMES: tuple[str, ...] = ("Tango12", "Teamgeist", "Brazuca")
DRAG_COEFF_NAMES: tuple[str, ...] = ("a_c", "v_c", "v_s", "b_min", "b_max", "v_min", "v_max", "b_r")
DRAG_COEFFS: np.ndarray = np.array(
    [
        # a_c [-], v_c [m/s], v_s [m/s], b_min [-], b_max [-], v_min [m/s], v_max [m/s], b_r [-]
        [0.5452, 12.8600, 1.3040, 0.1657, 0.1953, 16.2200, 35.0000, 0.5332],  # Tango12
        [0.4927, 12.5800, 1.0710, 0.1440, 0.1540, 23.1700, 35.0000, 0.5140],  # Teamgeist
        [0.4740, 12.9200, 1.0000, 0.1657, 0.2112, 14.6100, 35.0000, 0.5397],  # Brazuca
    ]
)
"""Table 2: drag-coefficient fits (Kiratidis & Leinweber 2018), one row per ball type."""
DRAG_COEFFS.setflags(write=False)

AIR_DENSITY_RANGE_KGPM3: tuple[float, float] = (1.000, 1.205)
MASS_RANGE_KG: tuple[float, float] = (0.42, 0.45)
RADIUS_RANGE_M: tuple[float, float] = (0.1090, 0.1106)
"""Table 3: each drawn uniformly and independently for every flight."""

NOMINAL_AIR_DENSITY_KGPM3: float = 1.1025
NOMINAL_MASS_KG: float = 0.435
NOMINAL_RADIUS_M: float = 0.1098
"""Midpoints of Table 3: the ball of the scene files and of deterministic flights."""

AIR_KINEMATIC_VISCOSITY_M2PS: float = 1.5e-5
"""nu of air [m^2/s], for the Reynolds number Re = 2 r v / nu of the kl2018 lift law's reference point."""

KL2018_LIFT_ALPHA: float = 1.15
KL2018_LIFT_BETA: float = 0.83
"""C_L^fit = alpha Sp^beta (Kiratidis & Leinweber 2018, eq. 8), fitted to Teamgeist lift data."""
KL2018_REF_REYNOLDS: float = 333793.0
KL2018_REF_SPIN_PARAMETER: float = 0.19
"""The reference point (Re, Sp) of their eq. 9, at which its drag-based factor is 1."""

GOFF2010_CD_LOW: float = 0.155
GOFF2010_CD_STEP: float = 0.346
GOFF2010_CD_SPEED_MPS: float = 12.19
GOFF2010_CD_WIDTH_MPS: float = 1.309
"""No-spin Teamgeist drag of Goff & Carre 2010: C_D = low + step / (1 + exp((v - speed) / width))."""
GOFF2010_SPIN_CD_SCALE: float = 0.4127
GOFF2010_SPIN_CD_EXPONENT: float = 0.3056
GOFF2010_SPIN_CD_MIN_SP: float = 0.05
"""Spinning-ball drag of Goff & Carre 2010: C_D = scale Sp^exponent where Sp > min_sp and v > speed."""
