"""``Chip-v0``: chip a free kick over or around a human wall into the goal (paper Scenario 2, SPEC §5).

The goal line is the plane y = 0, the goal centre (0, 0, 1.22) with |x| <= 3.66 and
0 < z < 2.44. The wall (6 m wide, top at 2 z_w = 2.4 m) stands parallel to the goal line,
9.15-11 m from the ball on the segment from the ball to (0, 0). The direction requirement
``dr`` says how to pass it: 1 on the -x side, 2 over the top, 3 on the +x side.

Pieces: :meth:`ChipTask.sample_states` (initialize), the state itself is the observation,
:func:`wall_breach` and :meth:`ChipTask.outcome` (events, reward and success).
"""

from __future__ import annotations

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event, FlightParams, FlightResult
from football_bench.tasks.base import Outcome, Task, TaskEvent, time_reward

X_RANGE_M = (-20.0, 20.0)
Y_RANGE_M = (-25.0, -15.0)
WALL_DISTANCE_RANGE_M = (9.15, 11.0)
WALL_HALF_WIDTH_M = 3.0
WALL_HALF_HEIGHT_M = 1.2
GOAL_CENTRE_M = np.array([0.0, 0.0, 1.22])
GOAL_HALF_WIDTH_M = 3.66
GOAL_HEIGHT_M = 2.44
WALL_PLANE, GOAL_PLANE = 0, 1


def wall_breach(dr: np.ndarray, x_f: np.ndarray, z_f: np.ndarray, x_w: np.ndarray, z_w: np.ndarray) -> np.ndarray:
    """Eq. 44: whether crossing the wall plane at (x_f, z_f) breaks direction requirement ``dr``."""
    return np.select(
        [dr == 1, dr == 2, dr == 3],
        [
            x_f >= x_w - WALL_HALF_WIDTH_M,
            (np.abs(x_f - x_w) > WALL_HALF_WIDTH_M) | (z_f <= 2.0 * z_w),
            x_f <= x_w + WALL_HALF_WIDTH_M,
        ],
        True,
    )


def wall_reward(dr: np.ndarray, x_f: np.ndarray, z_f: np.ndarray, x_w: np.ndarray, z_w: np.ndarray) -> np.ndarray:
    """Eq. 46, R22, for breaching crossings. For ``dr = 2`` a crossing beside the wall
    (|x_f - x_w| > 3) takes the beside branch even when it is also below the top."""
    beside = np.abs(x_f - x_w) > WALL_HALF_WIDTH_M
    return np.select(
        [dr == 1, (dr == 2) & beside, dr == 2, dr == 3],
        [
            -0.17 * (x_f - x_w + WALL_HALF_WIDTH_M),
            -0.17 * (np.abs(x_w - x_f) - WALL_HALF_WIDTH_M) - 0.5,
            -0.21 * (2.0 * z_w - z_f),
            -0.17 * (x_w + WALL_HALF_WIDTH_M - x_f),
        ],
        0.0,
    )


def goal_accuracy_reward(end: np.ndarray) -> np.ndarray:
    """Eq. 47, r23a, at the goal-plane crossing: wide first, then over the bar, else in the frame."""
    dx = np.abs(end[:, 0] - GOAL_CENTRE_M[0])
    dz = end[:, 2] - GOAL_CENTRE_M[2]
    d = np.linalg.norm(end - GOAL_CENTRE_M, axis=1)
    return np.select(
        [dx > GOAL_HALF_WIDTH_M, dz > GOAL_HEIGHT_M / 2.0],
        [-0.068 * dx + 0.75, -0.14 * dz + 1.1708],
        -0.26 * d + 3.0,
    )


class ChipTask(Task):
    id = "Chip-v0"
    name = "chip"
    version = 0
    obs_names = ("x0", "y0", "z0", "dr", "x_w", "y_w", "z_w")
    # z0 may be any height under the ceiling and z_w any half-height up to 2.4 m; v0 draws 0 and 1.2.
    obs_low = np.array([-20.0, -25.0, 0.0, 1.0, -20.0, -25.0, 0.0])
    obs_high = np.array([20.0, -15.0, 12.0, 3.0, 20.0, 0.0, 2.4])
    scene_xml = K.SCENE_CHIP_XML

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """x0 ~ U[-20, 20], y0 ~ U[-25, -15], z0 = 0; the wall's centre on the segment from the
        ball to (0, 0) at a distance ~ U[9.15, 11] m from the ball, z_w = 1.2; dr uniform in
        {1, 2, 3}. Each state maps one row of four uniforms (x0, y0, wall distance, dr), so
        the first m states of any draw of n >= m are the same."""
        u = rng.random((n, 4))
        x0 = X_RANGE_M[0] + (X_RANGE_M[1] - X_RANGE_M[0]) * u[:, 0]
        y0 = Y_RANGE_M[0] + (Y_RANGE_M[1] - Y_RANGE_M[0]) * u[:, 1]
        dist = WALL_DISTANCE_RANGE_M[0] + (WALL_DISTANCE_RANGE_M[1] - WALL_DISTANCE_RANGE_M[0]) * u[:, 2]
        dr = 1.0 + np.floor(3.0 * u[:, 3])
        to_goal = -np.column_stack([x0, y0]) / np.hypot(x0, y0)[:, None]
        wall = np.column_stack([x0, y0]) + dist[:, None] * to_goal
        return np.column_stack([x0, y0, np.zeros(n), dr, wall, np.full(n, WALL_HALF_HEIGHT_M)])

    def check_states(self, states: np.ndarray) -> np.ndarray:
        arr = super().check_states(states)
        if not np.all(np.isin(arr[:, 3], (1.0, 2.0, 3.0))):
            raise ValueError(f"{self.id} state dr (column 3) must be 1, 2 or 3; got {np.unique(arr[:, 3])}.")
        return arr

    def fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dr = 3 states mirrored into dr = 1 ones (x0 and x_w flip sign); the state distribution, the
        wall rule and the reward are symmetric in x, so the mirrored kick scores the same."""
        folded = self.check_states(states).copy()
        mirrored = folded[:, 3] == 3.0
        folded[mirrored, 0] *= -1.0
        folded[mirrored, 4] *= -1.0
        folded[mirrored, 3] = 1.0
        return folded, mirrored

    def planes(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The wall plane y = y_w is reported (a crossing that meets dr flies on), the goal plane y = 0 stops."""
        planes = np.column_stack([states[:, 5], np.zeros(states.shape[0])])
        return planes, np.array([False, True])

    def outcome(self, states: np.ndarray, result: FlightResult, params: FlightParams) -> Outcome:
        """Events in the order they happen, first one wins: ground or ceiling (R21 = -2 delta),
        a wall-plane crossing in breach of dr (R22), the goal plane (R23 = r23a / 2 + r23b / 2)."""
        p0, dr, x_w, z_w = states[:, 0:3], states[:, 3], states[:, 4], states[:, 6]
        wall_t, wall_p = result.cross_t_s[:, WALL_PLANE], result.cross_pos_m[:, WALL_PLANE]
        breach = ~np.isnan(wall_t) & wall_breach(dr, wall_p[:, 0], wall_p[:, 2], x_w, z_w)
        end = np.where(breach[:, None], wall_p, result.end_pos_m)
        t_f = np.where(breach, wall_t, result.t_f_s)
        event = np.select(
            [breach, result.event == Event.GROUND, result.event == Event.CEILING, result.event == Event.PLANE],
            [TaskEvent.WALL, TaskEvent.GROUND, TaskEvent.CEILING, TaskEvent.GOAL_PLANE],
            TaskEvent.TIMEOUT,
        )
        d_d = np.linalg.norm(p0 - GOAL_CENTRE_M, axis=1)
        delta = np.linalg.norm(end - GOAL_CENTRE_M, axis=1) / d_d
        t_s = t_f / d_d
        on_ground = (event == TaskEvent.GROUND) | (event == TaskEvent.CEILING) | (event == TaskEvent.TIMEOUT)
        at_wall = event == TaskEvent.WALL
        at_goal = event == TaskEvent.GOAL_PLANE
        terms = {
            "miss": np.where(on_ground, -2.0 * delta, 0.0),
            "wall": np.where(at_wall, wall_reward(dr, end[:, 0], end[:, 2], x_w, z_w), 0.0),
            "goal_accuracy": np.where(at_goal, 0.5 * goal_accuracy_reward(end), 0.0),
            "goal_time": np.where(at_goal, 0.5 * time_reward(t_s), 0.0),
        }
        in_frame = (np.abs(end[:, 0]) < GOAL_HALF_WIDTH_M) & (end[:, 2] > 0.0) & (end[:, 2] < GOAL_HEIGHT_M)
        return Outcome(
            reward=terms["miss"] + terms["wall"] + terms["goal_accuracy"] + terms["goal_time"],
            terms=terms,
            success=at_goal & in_frame,
            event=event,
            end_pos_m=end,
            t_f_s=t_f,
            t_s_spm=t_s,
            delta=delta,
            params=params.as_dict(),
        )
