"""Reference agent for Chip-v0: slow lobs curled around the wall by full sidespin, fixed by hand.

dr = 1 and 3: a 22 m/s kick at 26 degrees of elevation, aimed 21 degrees off the line to the
goal centre towards the required side, with the spin cap's sidespin about the vertical, so the
ball rises past the wall's corner and curls back towards the goal. dr = 2: the heuristic agent's
lob over the wall. One kick shape for every distance: it shows how far a hand-made curl gets, and
it is where IRRL's Chip-v0 actor starts (its config's ``start_agent``). The numbers come from the
slow curled kicks a trained actor and the planner use beside the wall (docs/results.md).
"""

from __future__ import annotations

import numpy as np
from heuristic import chip_kicks

from football_bench.physics import constants as C
from football_bench.tasks import kick_to_action

SPEED_MPS = 22.0
ELEVATION = np.radians(26.0)
AIM_OFF = np.radians(21.0)
"""Azimuth of the kick off the line to the goal centre, towards the side the ball must pass."""


def curl_kicks(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity [m/s] and spin [rad/s] of the side kicks of every state (dr = 2 states included)."""
    side = np.where(obs[:, 3] == 3, -1.0, 1.0)
    azimuth = np.arctan2(-obs[:, 1], -obs[:, 0]) + side * AIM_OFF
    horizontal = SPEED_MPS * np.cos(ELEVATION)
    vel = np.column_stack(
        [horizontal * np.cos(azimuth), horizontal * np.sin(azimuth), np.full(len(obs), SPEED_MPS * np.sin(ELEVATION))]
    )
    spin = np.zeros_like(vel)
    spin[:, 2] = -side * C.MAX_SPIN_RADPS
    return vel, spin


class Agent:
    name = "curl"
    category = "heuristic"

    def __init__(self, spec) -> None:
        if spec.task_name != "chip":
            raise ValueError(f"the curl agent kicks Chip-v0 only, not {spec.task_id}; use agents/heuristic.py there.")

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        vel = chip_kicks(obs)
        lob = kick_to_action(vel, np.zeros_like(vel))
        curl = kick_to_action(*curl_kicks(obs))
        return np.where((obs[:, 3] == 2)[:, None], lob, curl).astype(np.float32)
