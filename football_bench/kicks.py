"""Hand-made kick laws: the vacuum-ballistic heuristic (both tasks) and Chip-v0's curled lob.

They anchor the scale (``agents/heuristic.py`` and ``agents/curl.py`` are these agents), give the
planner its starting kicks, and a training config may start its actor from one by name
(``start_agent = "curl"``): library code, so that a config works wherever the package is installed.
"""

from __future__ import annotations

import hashlib
from importlib import resources
from pathlib import Path

import numpy as np

from football_bench.evaluation.contract import LoadedAgent, TaskSpec, load_agent
from football_bench.physics import constants as C
from football_bench.tasks import kick_to_action

G = C.GRAVITY_MPS2
PASS_ELEVATION = np.radians(20.0)
SIDE_ELEVATION = np.radians(15.0)
WALL_CLEARANCE_M = 0.5
GOAL_Z_M = 1.22

CURL_SPEED_MPS = 22.0
CURL_ELEVATION = np.radians(26.0)
CURL_AIM_OFF = np.radians(21.0)
"""Azimuth of the curled kick off the line to the goal centre, towards the side the ball must pass."""


def _cap(vel: np.ndarray) -> np.ndarray:
    speed = np.linalg.norm(vel, axis=1, keepdims=True)
    return vel * np.minimum(1.0, C.MAX_SPEED_MPS / np.maximum(speed, 1e-12))


def pass_kicks(obs: np.ndarray) -> np.ndarray:
    """Pass-v0: velocity [m/s] of a 20-degree kick to where the runner is when a vacuum flight lands
    (a fixed point in the flight time, solved by bisection)."""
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
    """Chip-v0: velocity [m/s] of a vacuum lob 0.5 m over the wall to the goal centre (dr = 2), or of a
    15-degree kick straight past the wall's required side to the nearest goal point that allows it."""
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


SHOT_SPEED_MPS = 30.0
SHOT_TARGET_X_M = 3.0
SHOT_TARGET_Z_M = 1.2


def through_goal_line(take_off: np.ndarray, x_m: np.ndarray | float, z_m: float, speed_mps: float) -> np.ndarray:
    """Velocity [m/s] of the low vacuum trajectory from ``take_off`` (rows of x, y [m]) through the
    goal-line point (x_m, 0, z_m) at ``speed_mps`` (the 45-degree lob where that speed cannot get there)."""
    offset = np.column_stack([x_m - take_off[:, 0], -take_off[:, 1]])
    s = np.linalg.norm(offset, axis=1)
    v2 = speed_mps**2
    disc = np.maximum(v2**2 - G * (G * s**2 + 2.0 * z_m * v2), 0.0)
    angle = np.arctan((v2 - np.sqrt(disc)) / (G * s))
    horizontal = speed_mps * np.cos(angle)
    return _cap(np.column_stack([horizontal[:, None] * offset / s[:, None], speed_mps * np.sin(angle)]))


def shot_kicks(obs: np.ndarray) -> np.ndarray:
    """Shot-v0: velocity [m/s] of a flat 30 m/s vacuum kick through the goal-line point (3 m, 1.2 m) on the
    side away from the keeper."""
    x_t = np.where(obs[:, 3] >= 0.0, -SHOT_TARGET_X_M, SHOT_TARGET_X_M)
    return through_goal_line(obs[:, 0:2], x_t, SHOT_TARGET_Z_M, SHOT_SPEED_MPS)


def curl_kicks(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Chip-v0: velocity [m/s] and spin [rad/s] of a 22 m/s kick at 26 degrees, aimed 21 degrees off the
    line to the goal centre towards the required side, with the spin cap's sidespin about the vertical
    that curls it back (computed for every state, dr = 2 included)."""
    side = np.where(obs[:, 3] == 3, -1.0, 1.0)
    azimuth = np.arctan2(-obs[:, 1], -obs[:, 0]) + side * CURL_AIM_OFF
    horizontal = CURL_SPEED_MPS * np.cos(CURL_ELEVATION)
    vel = np.column_stack(
        [
            horizontal * np.cos(azimuth),
            horizontal * np.sin(azimuth),
            np.full(len(obs), CURL_SPEED_MPS * np.sin(CURL_ELEVATION)),
        ]
    )
    spin = np.zeros_like(vel)
    spin[:, 2] = -side * C.MAX_SPIN_RADPS
    return vel, spin


class HeuristicAgent:
    """Aims with vacuum ballistics and no spin (``pass_kicks``, ``chip_kicks``): its misses show how much
    drag and Magnus lift matter."""

    name = "heuristic"
    category = "heuristic"

    def __init__(self, spec: TaskSpec) -> None:
        self.kicks = {"pass": pass_kicks, "chip": chip_kicks, "shot": shot_kicks}[spec.task_name]

    def act(self, obs: np.ndarray) -> np.ndarray:
        vel = self.kicks(np.asarray(obs, dtype=np.float64))
        return kick_to_action(vel, np.zeros_like(vel)).astype(np.float32)


class CurlAgent:
    """Chip-v0 only: the curled kick of ``curl_kicks`` beside the wall (dr = 1, 3), the heuristic's lob over it
    (dr = 2). One kick shape for every distance: how far a hand-made curl gets, and where IRRL's Chip-v0
    actor starts."""

    name = "curl"
    category = "heuristic"

    def __init__(self, spec: TaskSpec) -> None:
        if spec.task_name != "chip":
            raise ValueError(f"the curl agent kicks Chip-v0 only, not {spec.task_id}; use the heuristic agent there.")

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        vel = chip_kicks(obs)
        lob = kick_to_action(vel, np.zeros_like(vel))
        curl = kick_to_action(*curl_kicks(obs))
        return np.where((obs[:, 3] == 2)[:, None], lob, curl).astype(np.float32)


KICK_LAWS: dict[str, type[HeuristicAgent] | type[CurlAgent]] = {"heuristic": HeuristicAgent, "curl": CurlAgent}
"""The agents a config's ``start_agent`` may name."""


def load_start_agent(start: str, spec: TaskSpec) -> LoadedAgent:
    """A config's ``start_agent``: a kick law of ``KICK_LAWS`` by name (its sha256 that of this module's
    source), else the path of an agent file, relative to the working directory."""
    if start not in KICK_LAWS:
        if not Path(start).is_file():
            raise ValueError(
                f"start_agent {start!r}: neither a kick law ({', '.join(KICK_LAWS)}) nor an agent file; "
                'give one of those, or start_agent = "" for the random initialization.'
            )
        return load_agent(start, spec)
    source = resources.files(__package__).joinpath("kicks.py")
    agent = KICK_LAWS[start](spec)
    return LoadedAgent(agent, agent.name, Path(str(source)), hashlib.sha256(source.read_bytes()).hexdigest())
