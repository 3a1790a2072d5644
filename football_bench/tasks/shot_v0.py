"""``Shot-v0``: a direct free kick past a goalkeeper who reacts to it (SPEC §9; beyond the paper).

The goal is Chip-v0's: goal line y = 0, centre (0, 0, 1.22), |x| <= 3.66, 0 < z < 2.44. No
wall: a keeper stands on the goal line at x_k and, after his reaction time of 0.25 s, moves
his hands (centre (x_k, 1.0), reach 1 m) straight towards the crossing point at 4 m/s. A
shot in the frame is saved when the keeper's reach covers the crossing point when the ball
gets there; power (an early crossing) and placement (far from the keeper) trade off.

Pieces: :meth:`ShotTask.sample_states` (initialize), the state itself is the observation,
:func:`keeper_margin` and :meth:`ShotTask.outcome` (events, reward and success).
"""

from __future__ import annotations

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event, FlightParams, FlightResult
from football_bench.tasks.base import Outcome, Task, TaskEvent

X_RANGE_M = (-15.0, 15.0)
Y_RANGE_M = (-30.0, -18.0)
KEEPER_RANGE_M = (-1.0, 1.0)
GOAL_CENTRE_M = np.array([0.0, 0.0, 1.22])
GOAL_HALF_WIDTH_M = 3.66
GOAL_HEIGHT_M = 2.44
KEEPER_REACTION_S = 0.25
KEEPER_SPEED_MPS = 4.0
KEEPER_REACH_M = 1.0
KEEPER_HANDS_Z_M = 1.0
SAVE_SOFTNESS_M = 0.5
"""Scale of the margin in the in-frame reward ``1.5 + 0.5 tanh(m / 0.5)``."""


def keeper_reach(t_f_s: np.ndarray) -> np.ndarray:
    """How far from the hands' centre [m] the keeper reaches at time ``t_f_s`` after the kick."""
    return KEEPER_REACH_M + KEEPER_SPEED_MPS * np.maximum(np.asarray(t_f_s) - KEEPER_REACTION_S, 0.0)


def keeper_margin(x_f: np.ndarray, z_f: np.ndarray, t_f_s: np.ndarray, x_k: np.ndarray) -> np.ndarray:
    """Signed margin [m] of a goal-plane crossing at (x_f, z_f) at ``t_f_s`` past a keeper at x_k:
    the distance from his hands' centre less his reach then. ``<= 0``: saved."""
    d_k = np.hypot(np.asarray(x_f) - x_k, np.asarray(z_f) - KEEPER_HANDS_Z_M)
    return d_k - keeper_reach(t_f_s)


def off_target_reward(end: np.ndarray) -> np.ndarray:
    """Eq. 47's outer branches at a goal-plane crossing outside the frame: wide first, then over the bar."""
    dx = np.abs(end[:, 0] - GOAL_CENTRE_M[0])
    return np.where(dx > GOAL_HALF_WIDTH_M, -0.068 * dx + 0.75, -0.14 * (end[:, 2] - GOAL_CENTRE_M[2]) + 1.1708)


class ShotTask(Task):
    id = "Shot-v0"
    name = "shot"
    version = 0
    obs_names = ("x0", "y0", "z0", "x_k")
    obs_low = np.array([-15.0, -30.0, 0.0, -1.0])
    obs_high = np.array([15.0, -18.0, 12.0, 1.0])  # z0: any height under the ceiling; v0 draws 0
    scene_xml = K.SCENE_SHOT_XML

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """x0 ~ U[-15, 15], y0 ~ U[-30, -18], z0 = 0, keeper x_k ~ U[-1, 1]. Each state maps one row of
        three uniforms, so the first m states of any draw of n >= m are the same."""
        u = rng.random((n, 3))
        x0 = X_RANGE_M[0] + (X_RANGE_M[1] - X_RANGE_M[0]) * u[:, 0]
        y0 = Y_RANGE_M[0] + (Y_RANGE_M[1] - Y_RANGE_M[0]) * u[:, 1]
        x_k = KEEPER_RANGE_M[0] + (KEEPER_RANGE_M[1] - KEEPER_RANGE_M[0]) * u[:, 2]
        return np.column_stack([x0, y0, np.zeros(n), x_k])

    def fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States with x0 > 0 mirrored to x0 < 0 (x0 and x_k flip sign): the state distribution, the goal,
        the keeper and the reward are symmetric in x, so the mirrored kick scores the same."""
        folded = self.check_states(states).copy()
        mirrored = folded[:, 0] > 0.0
        folded[mirrored, 0] *= -1.0
        folded[mirrored, 3] *= -1.0
        return folded, mirrored

    def planes(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The goal plane y = 0 ends the flight."""
        return np.zeros((states.shape[0], 1)), np.array([True])

    def outcome(self, states: np.ndarray, result: FlightResult, params: FlightParams) -> Outcome:
        """First event wins: ground or ceiling (``-2 delta``); the goal plane outside the frame (eq. 47's
        outer branches) or in it (``1.5 + 0.5 tanh(m / 0.5)``, m the keeper margin). Success: in the
        frame and not saved (m > 0)."""
        p0, x_k, end, t_f = states[:, 0:3], states[:, 3], result.end_pos_m, result.t_f_s
        event = np.select(
            [result.event == Event.GROUND, result.event == Event.CEILING, result.event == Event.PLANE],
            [TaskEvent.GROUND, TaskEvent.CEILING, TaskEvent.GOAL_PLANE],
            TaskEvent.TIMEOUT,
        )
        d_d = np.linalg.norm(p0 - GOAL_CENTRE_M, axis=1)
        delta = np.linalg.norm(end - GOAL_CENTRE_M, axis=1) / d_d
        at_goal = event == TaskEvent.GOAL_PLANE
        in_frame = at_goal & (np.abs(end[:, 0]) < GOAL_HALF_WIDTH_M) & (end[:, 2] > 0.0) & (end[:, 2] < GOAL_HEIGHT_M)
        margin = np.where(at_goal, keeper_margin(end[:, 0], end[:, 2], t_f, x_k), np.nan)
        terms = {
            "miss": np.where(at_goal, 0.0, -2.0 * delta),
            "off_target": np.where(at_goal & ~in_frame, off_target_reward(end), 0.0),
            "on_target": np.where(in_frame, 1.5 + 0.5 * np.tanh(np.nan_to_num(margin) / SAVE_SOFTNESS_M), 0.0),
        }
        return Outcome(
            reward=terms["miss"] + terms["off_target"] + terms["on_target"],
            terms=terms,
            success=in_frame & (margin > 0.0),
            event=event,
            end_pos_m=end,
            t_f_s=t_f,
            t_s_spm=t_f / d_d,
            delta=delta,
            params=params.as_dict(),
            extras={"keeper_margin": margin},
        )
