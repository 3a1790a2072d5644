"""The goal that the free-kick tasks aim at, and how their plots show a kick's end against it.

The goal line is the plane y = 0; the goal's centre is (0, 0, 1.22), its frame |x| <= 3.66 and
0 < z < 2.44. The events are evaluated on the ball centre.
"""

from __future__ import annotations

import numpy as np

from football_bench.tasks.base import EndView, Outcome, Outline, TaskEvent
from football_bench.tasks.xp import Array, array_namespace

GOAL_CENTRE_M = np.array([0.0, 0.0, 1.22])
GOAL_HALF_WIDTH_M = 3.66
GOAL_HEIGHT_M = 2.44
GOAL_FRAME = Outline("rect", (-GOAL_HALF_WIDTH_M, 0.0), (2 * GOAL_HALF_WIDTH_M, GOAL_HEIGHT_M))
"""The goal frame in the goal plane (x, z)."""


def in_frame(end: Array) -> Array:
    """Whether the goal-plane crossings ``end`` ``(n, 3)`` [m] lie inside the frame."""
    return (abs(end[:, 0]) < GOAL_HALF_WIDTH_M) & (end[:, 2] > 0.0) & (end[:, 2] < GOAL_HEIGHT_M)


def outside_frame_reward(end: Array) -> Array:
    """Eq. 47's outer branches at goal-plane crossings ``end`` ``(n, 3)`` [m]: wide (|x| > 3.66) first,
    ``-0.068 |x| + 0.75``, else over the bar, ``-0.14 (z - 1.22) + 1.1708``."""
    xp = array_namespace(end)
    dx = abs(end[:, 0] - GOAL_CENTRE_M[0])
    return xp.where(dx > GOAL_HALF_WIDTH_M, -0.068 * dx + 0.75, -0.14 * (end[:, 2] - GOAL_CENTRE_M[2]) + 1.1708)


def goal_plane_view(outcome: Outcome) -> EndView:
    """Ends in the goal plane (x, z); a landing plot places the flights that reached it."""
    end = outcome.end_pos_m
    return EndView(
        points=end[:, [0, 2]],
        placed=outcome.event == TaskEvent.GOAL_PLANE,
        xlabel="x at the goal line [m]",
        ylabel="z at the goal line [m]",
        limits=((-12.0, 12.0), (0.0, 8.0)),
        unplaced="not at the goal plane",
    )
