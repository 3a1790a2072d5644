"""Reference agent: aims with vacuum ballistics and no spin, to anchor the scale.

Pass-v0: kick at 20 degrees of elevation towards where the runner will be when a vacuum
flight at that elevation lands (a fixed point in the flight time, solved by bisection).
Chip-v0: dr = 2 lobs through a point 0.5 m above the wall's top and the goal centre; dr = 1
and 3 kick straight past the wall's required side towards the nearest point of the goal
that allows it, at 15 degrees. Drag and Magnus lift are ignored: the misses show how much
they matter.
"""

from __future__ import annotations

import numpy as np

from football_bench.physics import constants as C
from football_bench.tasks import kick_to_action

G = C.GRAVITY_MPS2
PASS_ELEVATION = np.radians(20.0)
SIDE_ELEVATION = np.radians(15.0)
WALL_CLEARANCE_M = 0.5
GOAL_Z_M = 1.22


def _cap(vel: np.ndarray) -> np.ndarray:
    speed = np.linalg.norm(vel, axis=1, keepdims=True)
    return vel * np.minimum(1.0, C.MAX_SPEED_MPS / np.maximum(speed, 1e-12))


def pass_kicks(obs: np.ndarray) -> np.ndarray:
    p0, vm = obs[:, 0:2], obs[:, 3:5]
    k = 2.0 * np.tan(PASS_ELEVATION) / G  # vacuum: t_f^2 = k * range at this elevation
    lo, hi = np.zeros(len(obs)), np.full(len(obs), 10.0)
    for _ in range(60):
        t = 0.5 * (lo + hi)
        reach = np.linalg.norm(vm * t[:, None] - p0, axis=1)
        too_short = t**2 < k * reach
        lo, hi = np.where(too_short, t, lo), np.where(too_short, hi, t)
    t = 0.5 * (lo + hi)
    d = vm * t[:, None] - p0
    horizontal = d / t[:, None]
    vz = 0.5 * G * t
    return _cap(np.column_stack([horizontal, vz]))


def chip_kicks(obs: np.ndarray) -> np.ndarray:
    x0, y0, dr, x_w, y_w, z_w = obs[:, 0], obs[:, 1], obs[:, 3], obs[:, 4], obs[:, 5], obs[:, 6]
    frac = (y_w - y0) / -y0  # share of the way to the goal line at which the wall plane lies
    side = np.where(dr == 1, -1.0, 1.0)
    # The goal-line point whose straight path passes the wall's edge with 0.3 m to spare.
    x_edge = x_w + side * (3.0 + 0.3)
    x_t = np.where(dr == 2, 0.0, np.clip(x0 + (x_edge - x0) / frac, -3.3, 3.3))
    target = np.column_stack([x_t, np.zeros_like(x_t)])
    offset = target - np.column_stack([x0, y0])
    s_g = np.linalg.norm(offset, axis=1)
    heading = offset / s_g[:, None]
    s_w = frac * s_g
    # Lob: z(s) = a s - b s^2 through (s_w, top + clearance) and (s_g, goal centre height).
    z1 = 2.0 * z_w + WALL_CLEARANCE_M
    b = (z1 * s_g - GOAL_Z_M * s_w) / (s_w * s_g * (s_g - s_w))
    a = (z1 + b * s_w**2) / s_w
    lob_angle = np.arctan(a)
    lob_speed = np.sqrt(G / (2.0 * b * np.cos(lob_angle) ** 2))
    side_speed = np.sqrt(G * s_g**2 / (2 * np.cos(SIDE_ELEVATION) ** 2 * (s_g * np.tan(SIDE_ELEVATION) - GOAL_Z_M)))
    angle = np.where(dr == 2, lob_angle, SIDE_ELEVATION)
    speed = np.where(dr == 2, lob_speed, side_speed)
    vel = np.column_stack([(speed * np.cos(angle))[:, None] * heading, speed * np.sin(angle)])
    return _cap(vel)


class Agent:
    name = "heuristic"
    category = "heuristic"

    def __init__(self, spec) -> None:
        self.kicks = pass_kicks if spec.task_name == "pass" else chip_kicks

    def act(self, obs: np.ndarray) -> np.ndarray:
        vel = self.kicks(np.asarray(obs, dtype=np.float64))
        return kick_to_action(vel, np.zeros_like(vel)).astype(np.float32)
