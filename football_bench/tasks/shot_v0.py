"""``Shot-v0``: a direct free kick past a goalkeeper who reacts to it (SPEC §9; beyond the paper).

The goal is Chip-v0's: goal line y = 0, centre (0, 0, 1.22), |x| <= 3.66, 0 < z < 2.44. No
wall: a keeper stands on the goal line at x_k and, after his reaction time of 0.25 s, moves
his hands (centre (x_k, 1.0), reach 1 m) straight towards the crossing point at 4 m/s. A
shot in the frame is saved when the keeper's reach covers the crossing point when the ball
gets there; power (an early crossing) and placement (far from the keeper) trade off.

Pieces: :meth:`ShotTask.sample_states` (initialize), the state itself is the observation,
:func:`keeper_margin` and :meth:`ShotTask.outcome` (events, reward and success), :func:`keeper_pose`
(where the renderer draws the keeper), :func:`shot_kicks` (the heuristic kick law).
"""

from __future__ import annotations

import math

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event
from football_bench.physics import constants as C
from football_bench.tasks.action import cap_speed
from football_bench.tasks.base import EndView, KickLaw, Outcome, Outline, Pose, Task, TaskEvent, spinless
from football_bench.tasks.goal import GOAL_CENTRE_M, GOAL_FRAME, goal_plane_view, in_frame, outside_frame_reward
from football_bench.tasks.xp import Array, Flights, Params, array_namespace

KEEPER_BODY = "keeper/keeper"
"""The scene's mocap body that ``scene_poses`` moves."""
X_RANGE_M = (-15.0, 15.0)
Y_RANGE_M = (-30.0, -18.0)
KEEPER_RANGE_M = (-1.0, 1.0)
KEEPER_REACTION_S = 0.25
KEEPER_SPEED_MPS = 4.0
KEEPER_REACH_M = 1.0
KEEPER_HANDS_Z_M = 1.0
SAVE_SOFTNESS_M = 0.5
"""Scale of the margin in the in-frame reward ``1.5 + 0.5 tanh(m / 0.5)``."""
RELIABILITY_STATES = ((0.0, -20.0, 0.0, 0.0), (-12.0, -22.0, 0.0, -0.5), (12.0, -25.0, 0.0, 1.0))
HEURISTIC_SPEED_MPS = 30.0
HEURISTIC_TARGET_X_M = 3.0
HEURISTIC_TARGET_Z_M = 1.2


def keeper_reach(t_f_s: Array) -> Array:
    """How far from the hands' centre [m] the keeper reaches at time ``t_f_s`` after the kick."""
    xp = array_namespace(t_f_s)
    return KEEPER_REACH_M + KEEPER_SPEED_MPS * xp.maximum(xp.asarray(t_f_s) - KEEPER_REACTION_S, 0.0)


def keeper_margin(x_f: Array, z_f: Array, t_f_s: Array, x_k: Array) -> Array:
    """Signed margin [m] of a goal-plane crossing at (x_f, z_f) at ``t_f_s`` past a keeper at x_k:
    the distance from his hands' centre less his reach then. ``<= 0``: saved."""
    xp = array_namespace(x_f, z_f, t_f_s, x_k)
    d_k = xp.hypot(xp.asarray(x_f) - x_k, xp.asarray(z_f) - KEEPER_HANDS_Z_M)
    return d_k - keeper_reach(t_f_s)


def keeper_pose(x_k: float, t_s: float, end_m: np.ndarray) -> Pose:
    """Where the keeper's hands' centre is at time ``t_s`` after the kick, and how far he has rolled, for a
    flight ending at ``end_m`` [m]: still at (x_k, 0, 1.0) until his reaction time, then moving straight
    towards the ball's goal-plane point (x_f, 0, z_f) at his dive speed until his reach covers it; rolled
    about the y axis towards the dive, his upright axis turning towards the ball (at most to lying flat) in
    step with the way covered."""
    hands = np.array([x_k, 0.0, KEEPER_HANDS_Z_M])
    offset = np.array([end_m[0], 0.0, end_m[2]]) - hands
    distance = float(np.linalg.norm(offset))
    dive = max(distance - KEEPER_REACH_M, 0.0)
    covered = min(KEEPER_SPEED_MPS * max(t_s - KEEPER_REACTION_S, 0.0), dive)
    if covered == 0.0:
        return Pose((float(x_k), 0.0, KEEPER_HANDS_Z_M))
    direction = offset / distance
    roll = float(np.clip(math.atan2(direction[0], direction[2]), -math.pi / 2, math.pi / 2)) * covered / dive
    pos = hands + covered * direction
    return Pose((float(pos[0]), 0.0, float(pos[2])), (math.cos(roll / 2), 0.0, math.sin(roll / 2), 0.0))


def through_goal_line(take_off: np.ndarray, x_m: np.ndarray | float, z_m: float, speed_mps: float) -> np.ndarray:
    """Velocity [m/s] of the low vacuum trajectory from ``take_off`` (rows of x, y [m]) through the
    goal-line point (x_m, 0, z_m) at ``speed_mps`` (the 45-degree lob where that speed cannot get there)."""
    g = C.GRAVITY_MPS2
    offset = np.column_stack([x_m - take_off[:, 0], -take_off[:, 1]])
    s = np.linalg.norm(offset, axis=1)
    v2 = speed_mps**2
    disc = np.maximum(v2**2 - g * (g * s**2 + 2.0 * z_m * v2), 0.0)
    angle = np.arctan((v2 - np.sqrt(disc)) / (g * s))
    horizontal = speed_mps * np.cos(angle)
    return cap_speed(np.column_stack([horizontal[:, None] * offset / s[:, None], speed_mps * np.sin(angle)]))


def shot_kicks(obs: np.ndarray) -> np.ndarray:
    """Velocity [m/s] of a flat 30 m/s vacuum kick through the goal-line point (3 m, 1.2 m) on the side away
    from the keeper: the heuristic kick law."""
    x_t = np.where(obs[:, 3] >= 0.0, -HEURISTIC_TARGET_X_M, HEURISTIC_TARGET_X_M)
    return through_goal_line(obs[:, 0:2], x_t, HEURISTIC_TARGET_Z_M, HEURISTIC_SPEED_MPS)


class ShotTask(Task):
    id = "Shot-v0"
    name = "shot"
    version = 0
    obs_names = ("x0", "y0", "z0", "x_k")
    obs_low = np.array([-15.0, -30.0, 0.0, -1.0])
    obs_high = np.array([15.0, -18.0, 12.0, 1.0])  # z0: any height under the ceiling; v0 draws 0
    scene_xml = K.ASSETS_DIR / "scene_shot.xml"
    seed_key = 3
    reliability_labels = ("(0, -20) keeper 0", "(-12, -22) keeper -0.5", "(12, -25) keeper 1")
    doc = """``football_bench/Shot-v0``: a direct free kick past a goalkeeper who reacts after 0.25 s (SPEC §9).

    ## Observation space
    ``Box(4,)`` float32: ``(x0, y0, z0, x_k)``: take-off point [m] (x0 in [-15, 15], y0 in
    [-30, -18], z0 = 0) and the keeper's place on the goal line [m] (x_k in [-1, 1]). The goal
    line is y = 0, the goal 7.32 m x 2.44 m centred on x = 0.

    ## Action space
    ``Box(-1, 1, (6,))``: ``v = 34 (a0, a1, (a2 + 1) / 2)`` m/s, ``w = 62.8 (a3, a4, a5)`` rad/s,
    each capped at its magnitude limit (``football_bench.tasks.action_to_kick``).

    ## Reward
    First event wins: ground or ceiling, ``-2 delta`` (delta against the goal centre); the goal
    plane outside the frame, eq. 47's outer branches (wide ``-0.068 |x| + 0.75``, over the bar
    ``-0.14 (z - 1.22) + 1.1708``); in the frame ``1.5 + 0.5 tanh(m / 0.5)``, where the keeper
    margin ``m = |(x - x_k, z - 1)| - (1 + 4 max(t_f - 0.25, 0))`` [m] (saved when ``m <= 0``).
    ``info`` holds ``reward_miss``, ``reward_off_target`` and ``reward_on_target`` (summing to the
    reward), ``keeper_margin`` (+inf when the goal plane is not reached), ``delta``, ``t_f``,
    ``t_s`` (t_f / d_d), ``event`` (``ground``, ``ceiling``, ``goal_plane``), ``end_pos``,
    ``is_success`` and the flight's parameters.

    ## Episode end
    After one step. Success: the goal plane crossed in the frame and not saved (m > 0).

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: as specified in SPEC.md §9 (beyond the paper, which has no figures for it).
    """

    uniforms = 3

    def states_from_uniforms(self, u: Array) -> Array:
        """x0 ~ U[-15, 15], y0 ~ U[-30, -18], z0 = 0, keeper x_k ~ U[-1, 1]. Each state maps one row of
        three uniforms, so the first m states of any draw of n >= m are the same."""
        xp = array_namespace(u)
        x0 = X_RANGE_M[0] + (X_RANGE_M[1] - X_RANGE_M[0]) * u[:, 0]
        y0 = Y_RANGE_M[0] + (Y_RANGE_M[1] - Y_RANGE_M[0]) * u[:, 1]
        x_k = KEEPER_RANGE_M[0] + (KEEPER_RANGE_M[1] - KEEPER_RANGE_M[0]) * u[:, 2]
        return xp.column_stack([x0, y0, xp.zeros(u.shape[0]), x_k])

    def fold(self, states: Array) -> tuple[Array, Array]:
        """States with x0 > 0 mirrored to x0 < 0 (x0 and x_k flip sign): the state distribution, the goal,
        the keeper and the reward are symmetric in x, so the mirrored kick scores the same."""
        folded = self.own_copy(states)
        mirrored = folded[:, 0] > 0.0
        folded[mirrored, 0] *= -1.0
        folded[mirrored, 3] *= -1.0
        return folded, mirrored

    def planes(self, states: Array) -> tuple[Array, np.ndarray]:
        """The goal plane y = 0 ends the flight."""
        return array_namespace(states).zeros((states.shape[0], 1)), np.array([True])

    def outcome(self, states: Array, result: Flights, params: Params) -> Outcome:
        """First event wins: ground or ceiling (``-2 delta``); the goal plane outside the frame (eq. 47's
        outer branches) or in it (``1.5 + 0.5 tanh(m / 0.5)``, m the keeper margin). Success: in the
        frame and not saved (m > 0)."""
        xp = array_namespace(states)
        p0, x_k, end, t_f = states[:, 0:3], states[:, 3], result.end_pos_m, result.t_f_s
        event = xp.select(
            [result.event == Event.GROUND, result.event == Event.CEILING, result.event == Event.PLANE],
            [TaskEvent.GROUND, TaskEvent.CEILING, TaskEvent.GOAL_PLANE],
            TaskEvent.TIMEOUT,
        )
        centre = xp.asarray(GOAL_CENTRE_M)
        d_d = xp.linalg.norm(p0 - centre, axis=1)
        delta = xp.linalg.norm(end - centre, axis=1) / d_d
        at_goal = event == TaskEvent.GOAL_PLANE
        on_target = at_goal & in_frame(end)
        # Short of the goal plane the keeper never has to reach the ball: +inf (finite figures compare
        # equal to themselves, as gymnasium's determinism check needs; NaN would not).
        margin = xp.where(at_goal, keeper_margin(end[:, 0], end[:, 2], t_f, x_k), xp.inf)
        terms = {
            "miss": xp.where(at_goal, 0.0, -2.0 * delta),
            "off_target": xp.where(at_goal & ~on_target, outside_frame_reward(end), 0.0),
            "on_target": xp.where(on_target, 1.5 + 0.5 * xp.tanh(margin / SAVE_SOFTNESS_M), 0.0),
        }
        return Outcome(
            reward=terms["miss"] + terms["off_target"] + terms["on_target"],
            terms=terms,
            success=on_target & (margin > 0.0),
            event=event,
            end_pos_m=end,
            t_f_s=t_f,
            t_s_spm=t_f / d_d,
            delta=delta,
            params=params.as_dict(),
            extras={"keeper_margin": margin},
        )

    def reliability_states(self) -> np.ndarray:
        """Ball (0, -20, 0) keeper 0; ball (-12, -22, 0) keeper -0.5; ball (12, -25, 0) keeper 1.0."""
        return np.array(RELIABILITY_STATES)

    def scene_poses(self, state: np.ndarray, t_s: float, end_m: np.ndarray) -> dict[str, Pose]:
        """The keeper, diving (:func:`keeper_pose`)."""
        return {KEEPER_BODY: keeper_pose(float(state[3]), t_s, end_m)}

    def kick_laws(self) -> dict[str, KickLaw]:
        return {"heuristic": spinless(shot_kicks)}

    def end_view(self, states: np.ndarray, outcome: Outcome) -> EndView:
        return goal_plane_view(outcome)

    def outlines(self, state: np.ndarray | None = None) -> tuple[Outline, ...]:
        """The goal frame; with a state, the keeper's reach before he moves (dashed)."""
        if state is None:
            return (GOAL_FRAME,)
        return GOAL_FRAME, Outline("circle", (float(state[3]), KEEPER_HANDS_Z_M), (KEEPER_REACH_M,), True)
