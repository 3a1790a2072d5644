"""An independent reference for the flight model: the SPEC's equations written out again in
plain numpy and integrated by scipy's DOP853 at rtol = atol = 1e-10 with exact event location.

It shares no code with ``football_bench.physics``; only the Table 2 numbers and constants.
scipy looks for sign changes at its step ends only, and DOP853 takes long steps, so a ball
whose apex pokes above the ceiling (or that curls back over a plane) between two steps would
be missed: extremum events (v_z = 0, v_y = 0) catch those, and the crossing is then located
on the dense output.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from football_bench.physics import constants as C

TOL = 1e-10


def rhs(t: float, y: np.ndarray, rho: float, m: float, r: float, coeffs: np.ndarray) -> np.ndarray:
    a_c, v_c, v_s, b_min, b_max, v_min, v_max, b_r = coeffs
    v, w = y[3:6], y[6:9]
    speed = np.linalg.norm(v)
    out = np.empty(9)
    out[0:3] = v
    out[6:9] = -C.SPIN_DECAY_PER_S * w
    force = np.zeros(3)
    if speed > 0:
        sp = r * np.linalg.norm(w) / speed
        cd = (
            (a_c - b_min) / (1 + np.exp((speed - v_c) / v_s))
            + b_min
            + (speed - v_min) / (1 + np.exp(-(speed - v_min) / v_s)) * (b_max - b_min) / (v_max - v_min)
            + b_r * sp
        )
        cl = (1 - 2.5e-4 * speed**2) * sp**0.83
        force += -0.5 * cd * rho * np.pi * r**2 * speed * v
        cross = np.cross(w, v)
        norm = np.linalg.norm(cross)
        if norm > 0:
            force += 0.5 * cl * rho * np.pi * r**2 * speed**2 * cross / norm
    out[3:6] = force / m
    out[5] -= C.GRAVITY_MPS2
    return out


def reference_flight(
    pos0: np.ndarray,
    vel0: np.ndarray,
    omega0: np.ndarray,
    rho: float,
    m: float,
    r: float,
    ball_type: int,
    planes: tuple[float, ...] = (),
    ceiling: float = C.CEILING_Z_M,
) -> tuple[str, float, np.ndarray]:
    """(event, t_f, end position) of one flight that stops at every plane; events 'ground',
    'ceiling', 'plane<k>', 'timeout'."""
    from_ground = pos0[2] == 0.0
    # (name, state index, level, direction): the flight ends at the first of these crossings.
    levels = [("ground", 2, 0.0, -1), ("ceiling", 2, ceiling, 1)]
    levels += [(f"plane{k}", 1, c, 0) for k, c in enumerate(planes)]

    def level_event(index: int, level: float, direction: int, name: str):
        def event(t: float, y: np.ndarray, *a: float) -> float:
            if name == "ground" and from_ground:
                # z / t has the landing as its only root: the take-off is not a landing.
                return y[2] / t if t > 0 else y[5]
            return y[index] - level

        event.terminal, event.direction = True, direction
        return event

    def extremum(index: int):
        def event(t: float, y: np.ndarray, *a: float) -> float:
            return y[index + 3]

        return event

    events = [level_event(i, lv, d, name) for name, i, lv, d in levels] + [extremum(2), extremum(1)]
    y0 = np.concatenate([pos0, vel0, omega0])
    sol = solve_ivp(
        rhs,
        (0.0, C.FLIGHT_TIME_CAP_S),
        y0,
        method="DOP853",
        rtol=TOL,
        atol=TOL,
        events=events,
        dense_output=True,
        args=(rho, m, r, C.DRAG_COEFFS[ball_type]),
    )
    hits = [(te[0], k) for k, te in enumerate(sol.t_events[: len(levels)]) if te.size]
    t_end, end = min(hits) if hits else (float(sol.t[-1]), None)
    for k, (_, index, level, direction) in enumerate(levels):
        extrema = sol.t_events[len(levels) + (0 if index == 2 else 1)]
        for t_e in extrema[(extrema > 0) & (extrema < t_end)]:
            t_prev = sol.t[sol.t < t_e][-1]
            g_prev = sol.sol(t_prev)[index] - level
            g_e = sol.sol(t_e)[index] - level
            if g_prev * g_e < 0 and (direction == 0 or np.sign(g_e) == direction):
                t_c = brentq(lambda t, i=index, lv=level: sol.sol(t)[i] - lv, t_prev, t_e, xtol=1e-14, rtol=1e-14)
                if t_c < t_end:
                    t_end, end = t_c, k
    if end is None:
        return "timeout", t_end, sol.y[:3, -1]
    return levels[end][0], float(t_end), sol.sol(t_end)[:3]


def reference_flights(
    pos0: np.ndarray, vel0: np.ndarray, omega0: np.ndarray, params, planes: np.ndarray | None = None
) -> list[tuple[str, float, np.ndarray]]:
    """:func:`reference_flight` for every row, with per-flight ``FlightParams`` and planes."""
    return [
        reference_flight(
            pos0[i],
            vel0[i],
            omega0[i],
            params.air_density_kgpm3[i],
            params.mass_kg[i],
            params.radius_m[i],
            int(params.ball_type[i]),
            planes=() if planes is None else tuple(planes[i]),
        )
        for i in range(len(params))
    ]
