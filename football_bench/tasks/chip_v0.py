"""``Chip-v0``: chip a free kick over or around a human wall into the goal (paper Scenario 2, SPEC §5).

The goal line is the plane y = 0, the goal centre (0, 0, 1.22) with |x| <= 3.66 and
0 < z < 2.44. The wall (6 m wide, top at 2 z_w = 2.4 m) stands parallel to the goal line,
9.15-11 m from the ball on the segment from the ball to (0, 0). The direction requirement
``dr`` says how to pass it: 1 on the -x side, 2 over the top, 3 on the +x side.

Pieces: :meth:`ChipTask.sample_states` (initialize), the state itself is the observation,
:func:`wall_breach` and :meth:`ChipTask.outcome` (events, reward and success), :func:`chip_kicks`
and :func:`curl_kicks` (the hand-made kick laws).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event
from football_bench.physics import constants as C
from football_bench.tasks.action import cap_speed, kick_to_action
from football_bench.tasks.base import (
    EndView,
    KickLaw,
    Outcome,
    Outline,
    Pose,
    StateBreakdown,
    Task,
    TaskEvent,
    spinless,
    time_reward,
)
from football_bench.tasks.goal import (
    GOAL_CENTRE_M,
    GOAL_FRAME,
    GOAL_HALF_WIDTH_M,
    GOAL_HEIGHT_M,
    goal_plane_view,
    in_frame,
    outside_frame_reward,
)
from football_bench.tasks.xp import Array, Flights, Params, array_namespace

WALL_BODY = "wall/wall"
"""The scene's mocap body that ``scene_poses`` moves."""
X_RANGE_M = (-20.0, 20.0)
Y_RANGE_M = (-25.0, -15.0)
WALL_DISTANCE_RANGE_M = (9.15, 11.0)
WALL_HALF_WIDTH_M = 3.0
WALL_HALF_HEIGHT_M = 1.2
WALL_PLANE, GOAL_PLANE = 0, 1
RELIABILITY_BALL_M = np.array([-10.0, -20.0])
RELIABILITY_WALL_DISTANCE_M = 9.15
SIDE_BINS_M = np.arange(-20.0, 20.1, 5.0)
"""Bins of the side states' x (mirrored to dr = 1) in the side-state table of ``docs/results.md``."""

SIDE_ELEVATION = np.radians(15.0)
WALL_CLEARANCE_M = 0.5
CURL_SPEED_MPS = 22.0
CURL_ELEVATION = np.radians(26.0)
CURL_AIM_OFF = np.radians(21.0)
"""Azimuth of the curled kick off the line to the goal centre, towards the side the ball must pass."""


def wall_breach(dr: Array, x_f: Array, z_f: Array, x_w: Array, z_w: Array) -> Array:
    """Eq. 44: whether crossing the wall plane at (x_f, z_f) breaks direction requirement ``dr``."""
    return array_namespace(dr).select(
        [dr == 1, dr == 2, dr == 3],
        [
            x_f >= x_w - WALL_HALF_WIDTH_M,
            (abs(x_f - x_w) > WALL_HALF_WIDTH_M) | (z_f <= 2.0 * z_w),
            x_f <= x_w + WALL_HALF_WIDTH_M,
        ],
        True,
    )


def wall_reward(dr: Array, x_f: Array, z_f: Array, x_w: Array, z_w: Array) -> Array:
    """Eq. 46, R22, for breaching crossings. For ``dr = 2`` a crossing beside the wall
    (|x_f - x_w| > 3) takes the beside branch even when it is also below the top."""
    beside = abs(x_f - x_w) > WALL_HALF_WIDTH_M
    return array_namespace(dr).select(
        [dr == 1, (dr == 2) & beside, dr == 2, dr == 3],
        [
            -0.17 * (x_f - x_w + WALL_HALF_WIDTH_M),
            -0.17 * (abs(x_w - x_f) - WALL_HALF_WIDTH_M) - 0.5,
            -0.21 * (2.0 * z_w - z_f),
            -0.17 * (x_w + WALL_HALF_WIDTH_M - x_f),
        ],
        0.0,
    )


def chip_kicks(obs: np.ndarray) -> np.ndarray:
    """Velocity [m/s] of a vacuum lob 0.5 m over the wall to the goal centre (dr = 2), or of a 15-degree
    kick straight past the wall's required side to the nearest goal point that allows it: the heuristic
    kick law, whose misses show how much drag and Magnus lift matter."""
    g, goal_z = C.GRAVITY_MPS2, GOAL_CENTRE_M[2]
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
    b = (z1 * s_g - goal_z * s_w) / (s_w * s_g * (s_g - s_w))
    a = (z1 + b * s_w**2) / s_w
    lob_angle = np.arctan(a)
    lob_speed = np.sqrt(g / (2.0 * b * np.cos(lob_angle) ** 2))
    side_speed = np.sqrt(g * s_g**2 / (2 * np.cos(SIDE_ELEVATION) ** 2 * (s_g * np.tan(SIDE_ELEVATION) - goal_z)))
    angle = np.where(dr == 2, lob_angle, SIDE_ELEVATION)
    speed = np.where(dr == 2, lob_speed, side_speed)
    vel = np.column_stack([(speed * np.cos(angle))[:, None] * heading, speed * np.sin(angle)])
    return cap_speed(vel)


def curl_kicks(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity [m/s] and spin [rad/s] of a 22 m/s kick at 26 degrees, aimed 21 degrees off the line to
    the goal centre towards the required side, with the spin cap's sidespin about the vertical that curls
    it back (computed for every state, dr = 2 included)."""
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


def curl_law(obs: np.ndarray) -> np.ndarray:
    """The curl kick law (``agents/curl.py``, where IRRL's actor starts): ``curl_kicks`` beside the wall
    (dr = 1, 3), the heuristic's lob over it (dr = 2). One kick shape for every distance: it shows how far
    a hand-made curl gets."""
    vel = chip_kicks(obs)
    lob = kick_to_action(vel, np.zeros_like(vel))
    curl = kick_to_action(*curl_kicks(obs))
    return np.where((obs[:, 3] == 2)[:, None], lob, curl)


def goal_accuracy_reward(end: Array) -> Array:
    """Eq. 47, r23a, at the goal-plane crossing: wide first, then over the bar, else in the frame."""
    xp = array_namespace(end)
    wide = abs(end[:, 0] - GOAL_CENTRE_M[0]) > GOAL_HALF_WIDTH_M
    over = end[:, 2] - GOAL_CENTRE_M[2] > GOAL_HEIGHT_M / 2.0
    inside = ~wide & ~over
    d = xp.linalg.norm(end - xp.asarray(GOAL_CENTRE_M), axis=1)
    return xp.where(inside, -0.26 * d + 3.0, outside_frame_reward(end))


class ChipTask(Task):
    id = "Chip-v0"
    name = "chip"
    version = 0
    obs_names = ("x0", "y0", "z0", "dr", "x_w", "y_w", "z_w")
    # z0 may be any height under the ceiling and z_w any half-height up to 2.4 m; v0 draws 0 and 1.2.
    obs_low = np.array([-20.0, -25.0, 0.0, 1.0, -20.0, -25.0, 0.0])
    obs_high = np.array([20.0, -15.0, 12.0, 3.0, 20.0, 0.0, 2.4])
    scene_xml = K.ASSETS_DIR / "scene_chip.xml"
    seed_key = 2
    reliability_labels = ("dr=1 (-x side)", "dr=2 (over)", "dr=3 (+x side)")
    paper: ClassVar[dict[str, dict[str, float | None]]] = {
        "IRRL": {"Re": 0.977, "R_r": 0.9933, "t_a": None},
        "DDPG": {"Re": 0.911, "R_r": 0.9617, "t_a": None},
        "PPO": {"Re": 0.241, "R_r": None, "t_a": None},
    }
    doc = """``football_bench/Chip-v0``: a free kick over or around a human wall into the goal (Scenario 2).

    ## Observation space
    ``Box(7,)`` float32: ``(x0, y0, z0, dr, x_w, y_w, z_w)``: take-off point [m]
    (x0 in [-20, 20], y0 in [-25, -15], z0 = 0), direction requirement dr (1: pass the wall on
    its -x side, 2: over it, 3: on its +x side) and the wall's centre [m] (z_w = 1.2, the
    wall's top at 2 z_w). The goal line is y = 0, the goal 7.32 m x 2.44 m centred on x = 0.

    ## Action space
    ``Box(-1, 1, (6,))``: ``v = 34 (a0, a1, (a2 + 1) / 2)`` m/s, ``w = 62.8 (a3, a4, a5)`` rad/s,
    each capped at its magnitude limit (``football_bench.tasks.action_to_kick``).

    ## Reward
    First event wins: ground or ceiling, ``R21 = -2 delta`` (delta against the goal centre);
    crossing the wall plane in breach of dr, ``R22`` (eq. 46, four branches); crossing the goal
    plane, ``R23 = r23a / 2 + r23b / 2`` (eqs. 47-49). ``info`` holds ``reward_miss``,
    ``reward_wall``, ``reward_goal_accuracy`` and ``reward_goal_time`` (summing to the reward),
    ``delta``, ``t_f``, ``t_s`` (t_f / d_d), ``event`` (``ground``, ``ceiling``, ``wall``,
    ``goal_plane``), ``end_pos``, ``is_success`` and the flight's parameters.

    ## Episode end
    After one step. Success: the goal plane crossed with ``|x| < 3.66`` and ``0 < z < 2.44``,
    the wall rule met on the way.

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: the paper's scenario as specified in SPEC.md version 0.
    """

    uniforms = 4

    def states_from_uniforms(self, u: Array) -> Array:
        """x0 ~ U[-20, 20], y0 ~ U[-25, -15], z0 = 0; the wall's centre on the segment from the
        ball to (0, 0) at a distance ~ U[9.15, 11] m from the ball, z_w = 1.2; dr uniform in
        {1, 2, 3}. Each state maps one row of four uniforms (x0, y0, wall distance, dr), so
        the first m states of any draw of n >= m are the same."""
        xp = array_namespace(u)
        x0 = X_RANGE_M[0] + (X_RANGE_M[1] - X_RANGE_M[0]) * u[:, 0]
        y0 = Y_RANGE_M[0] + (Y_RANGE_M[1] - Y_RANGE_M[0]) * u[:, 1]
        dist = WALL_DISTANCE_RANGE_M[0] + (WALL_DISTANCE_RANGE_M[1] - WALL_DISTANCE_RANGE_M[0]) * u[:, 2]
        dr = 1.0 + xp.floor(3.0 * u[:, 3])
        to_goal = -xp.column_stack([x0, y0]) / xp.hypot(x0, y0)[:, None]
        wall = xp.column_stack([x0, y0]) + dist[:, None] * to_goal
        n = u.shape[0]
        return xp.column_stack([x0, y0, xp.zeros(n), dr, wall, xp.full(n, WALL_HALF_HEIGHT_M)])

    def check_states(self, states: np.ndarray) -> np.ndarray:
        arr = super().check_states(states)
        if not np.all(np.isin(arr[:, 3], (1.0, 2.0, 3.0))):
            raise ValueError(f"{self.id} state dr (column 3) must be 1, 2 or 3; got {np.unique(arr[:, 3])}.")
        return arr

    def fold(self, states: Array) -> tuple[Array, Array]:
        """dr = 3 states mirrored into dr = 1 ones (x0 and x_w flip sign); the state distribution, the
        wall rule and the reward are symmetric in x, so the mirrored kick scores the same."""
        folded = self.own_copy(states)
        mirrored = folded[:, 3] == 3.0
        folded[mirrored, 0] *= -1.0
        folded[mirrored, 4] *= -1.0
        folded[mirrored, 3] = 1.0
        return folded, mirrored

    def planes(self, states: Array) -> tuple[Array, np.ndarray]:
        """The wall plane y = y_w is reported (a crossing that meets dr flies on), the goal plane y = 0 stops."""
        xp = array_namespace(states)
        planes = xp.column_stack([states[:, 5], xp.zeros(states.shape[0])])
        return planes, np.array([False, True])

    def outcome(self, states: Array, result: Flights, params: Params) -> Outcome:
        """Events in the order they happen, first one wins: ground or ceiling (R21 = -2 delta),
        a wall-plane crossing in breach of dr (R22), the goal plane (R23 = r23a / 2 + r23b / 2)."""
        xp = array_namespace(states)
        p0, dr, x_w, z_w = states[:, 0:3], states[:, 3], states[:, 4], states[:, 6]
        wall_t, wall_p = result.cross_t_s[:, WALL_PLANE], result.cross_pos_m[:, WALL_PLANE]
        breach = ~xp.isnan(wall_t) & wall_breach(dr, wall_p[:, 0], wall_p[:, 2], x_w, z_w)
        end = xp.where(breach[:, None], wall_p, result.end_pos_m)
        t_f = xp.where(breach, wall_t, result.t_f_s)
        event = xp.select(
            [breach, result.event == Event.GROUND, result.event == Event.CEILING, result.event == Event.PLANE],
            [TaskEvent.WALL, TaskEvent.GROUND, TaskEvent.CEILING, TaskEvent.GOAL_PLANE],
            TaskEvent.TIMEOUT,
        )
        centre = xp.asarray(GOAL_CENTRE_M)
        d_d = xp.linalg.norm(p0 - centre, axis=1)
        delta = xp.linalg.norm(end - centre, axis=1) / d_d
        t_s = t_f / d_d
        on_ground = (event == TaskEvent.GROUND) | (event == TaskEvent.CEILING) | (event == TaskEvent.TIMEOUT)
        at_wall = event == TaskEvent.WALL
        at_goal = event == TaskEvent.GOAL_PLANE
        terms = {
            "miss": xp.where(on_ground, -2.0 * delta, 0.0),
            "wall": xp.where(at_wall, wall_reward(dr, end[:, 0], end[:, 2], x_w, z_w), 0.0),
            "goal_accuracy": xp.where(at_goal, 0.5 * goal_accuracy_reward(end), 0.0),
            "goal_time": xp.where(at_goal, 0.5 * time_reward(t_s), 0.0),
        }
        return Outcome(
            reward=terms["miss"] + terms["wall"] + terms["goal_accuracy"] + terms["goal_time"],
            terms=terms,
            success=at_goal & in_frame(end),
            event=event,
            end_pos_m=end,
            t_f_s=t_f,
            t_s_spm=t_s,
            delta=delta,
            params=params.as_dict(),
        )

    def reliability_states(self) -> np.ndarray:
        """Ball at (-10, -20, 0), the wall 9.15 m away on the line to the goal, dr = 1, 2, 3."""
        ball = RELIABILITY_BALL_M
        wall = ball + RELIABILITY_WALL_DISTANCE_M * (-ball) / np.linalg.norm(ball)
        return np.array([[*ball, 0.0, dr, *wall, WALL_HALF_HEIGHT_M] for dr in (1.0, 2.0, 3.0)])

    def scene_poses(self, state: np.ndarray, t_s: float, end_m: np.ndarray) -> dict[str, Pose]:
        """The wall, standing where the state puts it."""
        return {WALL_BODY: Pose((float(state[4]), float(state[5]), 0.0))}

    def kick_laws(self) -> dict[str, KickLaw]:
        return {"heuristic": spinless(chip_kicks), "curl": curl_law}

    def end_view(self, states: np.ndarray, outcome: Outcome) -> EndView:
        return goal_plane_view(outcome)

    def outlines(self, state: np.ndarray | None = None) -> tuple[Outline, ...]:
        """The goal frame; with a state, its wall's face too (dashed)."""
        if state is None:
            return (GOAL_FRAME,)
        wall = Outline(
            "rect", (float(state[4]) - WALL_HALF_WIDTH_M, 0.0), (2 * WALL_HALF_WIDTH_M, 2 * float(state[6])), True
        )
        return GOAL_FRAME, wall

    def breakdown(self, states: np.ndarray) -> StateBreakdown:
        """The side states (dr = 1 or 3) by the ball's x in the frame mirrored to dr = 1 (x < 0: the edge it
        must pass is the wall's outer one, away from the goal); dr = 2 states are left out."""
        dr = states[:, 3]
        x = np.where(dr == 1, states[:, 0], -states[:, 0])
        return StateBreakdown("side states (dr 1 or 3), x from", np.where(dr == 2, np.nan, x), SIDE_BINS_M)
