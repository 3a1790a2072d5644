"""``Pass-v0``: pass the ball to a player who runs while it flies (paper Scenario 1, SPEC §4).

The runner starts at the origin and runs at constant velocity ``(v_mx, v_my)`` until the
ball lands. The destination is where the runner is then, ``(v_mx t_f, v_my t_f, 0)``: it
depends on the flight time and is never shown to the agent.

Pieces: :meth:`PassTask.sample_states` (initialize), the state itself is the observation,
:meth:`PassTask.outcome` (events, reward and success), :func:`pass_kicks` (the heuristic kick law).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event
from football_bench.physics import constants as C
from football_bench.tasks.action import cap_speed
from football_bench.tasks.base import EndView, KickLaw, Outcome, Outline, Pose, Task, TaskEvent, spinless, time_reward
from football_bench.tasks.xp import Array, Flights, Params, array_namespace

RUNNER_BODY = "runner/runner"
PASSER_BODY = "passer/passer"
"""The scene's mocap bodies that ``scene_poses`` places."""
DISTANCE_RANGE_M = (5.0, 30.0)
MAX_RUNNER_SPEED_MPS = 10.0
SUCCESS_DELTA = 0.05
ACCURACY_WEIGHT = 14.0 / 9.0
TIME_WEIGHT = 4.0 / 9.0
HEURISTIC_ELEVATION = np.radians(20.0)
RELIABILITY_BALL_M = (0.0, -20.0, 0.0)
RELIABILITY_RUNS_MPS = ((6.0, 0.0), (-6.0, 0.0), (0.0, 6.0), (0.0, -6.0))


def runner_destination(states: Array, t_f_s: Array) -> Array:
    """Where the runner is when the ball's flight ends, ``(n, 3)`` [m]."""
    xp = array_namespace(states)
    return xp.column_stack([states[:, 3] * t_f_s, states[:, 4] * t_f_s, xp.zeros_like(t_f_s)])


def pass_kicks(obs: np.ndarray) -> np.ndarray:
    """Velocity [m/s] of a 20-degree kick to where the runner is when a vacuum flight lands (a fixed
    point in the flight time, solved by bisection): the heuristic kick law."""
    p0, vm = obs[:, 0:2], obs[:, 3:5]
    k = 2.0 * np.tan(HEURISTIC_ELEVATION) / C.GRAVITY_MPS2  # vacuum: t_f^2 = k * range at this elevation
    lo, hi = np.zeros(len(obs)), np.full(len(obs), 10.0)
    for _ in range(60):
        t = 0.5 * (lo + hi)
        reach = np.linalg.norm(vm * t[:, None] - p0, axis=1)
        too_short = t**2 < k * reach
        lo, hi = np.where(too_short, t, lo), np.where(too_short, hi, t)
    t = 0.5 * (lo + hi)
    d = vm * t[:, None] - p0
    horizontal = d / t[:, None]
    vz = 0.5 * C.GRAVITY_MPS2 * t
    return cap_speed(np.column_stack([horizontal, vz]))


class PassTask(Task):
    id = "Pass-v0"
    name = "pass"
    version = 0
    obs_names = ("x0", "y0", "z0", "v_mx", "v_my")
    obs_low = np.array([-30.0, -30.0, 0.0, -10.0, -10.0])
    obs_high = np.array([30.0, 30.0, 12.0, 10.0, 10.0])  # z0: any height under the ceiling; v0 draws 0
    scene_xml = K.ASSETS_DIR / "scene_pass.xml"
    seed_key = 1
    reliability_labels = ("runner +x", "runner -x", "runner +y", "runner -y")
    paper: ClassVar[dict[str, dict[str, float | None]]] = {
        "IRRL": {"Re": 0.982, "R_r": 1.0, "t_a": 0.0483},
        "DDPG": {"Re": 0.793, "R_r": 0.8488, "t_a": 0.0484},
        "PPO": {"Re": 0.805, "R_r": 0.9688, "t_a": 0.074},
    }
    doc = """``football_bench/Pass-v0``: pass to a player running at constant velocity (paper Scenario 1).

    ## Observation space
    ``Box(5,)`` float32, SI units: ``(x0, y0, z0, v_mx, v_my)``: the ball's take-off point [m]
    (5-30 m from the runner, z0 = 0) and the runner's velocity [m/s] (speed <= 10). The
    runner starts at the origin.

    ## Action space
    ``Box(-1, 1, (6,))``: ``v = 34 (a0, a1, (a2 + 1) / 2)`` m/s, ``w = 62.8 (a3, a4, a5)`` rad/s,
    each capped at its magnitude limit (``football_bench.tasks.action_to_kick``).

    ## Reward
    ``R1 = 14/9 (1 - delta^0.4) + 4/9 (1 - max(t_s - 0.055, 0)^0.15)`` (paper eq. 41), where
    ``delta`` is the ball's end distance from the runner's end position over its take-off
    distance from it and ``t_s = t_f / d_m``. ``info`` holds ``reward_accuracy`` and
    ``reward_time`` (summing to the reward), ``delta``, ``t_f``, ``t_s``, ``event``
    (``ground`` or ``ceiling``), ``end_pos``, ``is_success`` and the flight's parameters.

    ## Episode end
    After one step (``terminated=True``): the flight ends on the ground or at the 12 m ceiling.
    Success: landed with ``delta < 0.05``.

    ## Arguments
    ``engine`` ("fast" or "mujoco"), ``render_mode`` (None, "rgb_array" or "rgb_array_list").

    ## Version history
    v0: the paper's scenario as specified in SPEC.md version 0.
    """

    uniforms = 4

    def states_from_uniforms(self, u: Array) -> Array:
        """Take-off at distance d_m ~ U[5, 30] m in a uniform direction, z0 = 0; runner speed
        10 sqrt(U) m/s (uniform over the disc of radius 10 m/s) in a uniform direction.
        Each state maps one row of four uniforms (d_m, its direction, U, the runner's
        direction), so the first m states of any draw of n >= m are the same."""
        xp = array_namespace(u)
        d = DISTANCE_RANGE_M[0] + (DISTANCE_RANGE_M[1] - DISTANCE_RANGE_M[0]) * u[:, 0]
        theta = 2.0 * xp.pi * u[:, 1]
        speed = MAX_RUNNER_SPEED_MPS * xp.sqrt(u[:, 2])
        phi = 2.0 * xp.pi * u[:, 3]
        return xp.column_stack(
            [d * xp.cos(theta), d * xp.sin(theta), xp.zeros(u.shape[0]), speed * xp.cos(phi), speed * xp.sin(phi)]
        )

    def planes(self, states: Array) -> tuple[Array, np.ndarray]:
        return array_namespace(states).zeros((states.shape[0], 0)), np.zeros(0, dtype=bool)

    def reliability_states(self) -> np.ndarray:
        """Ball at (0, -20, 0); the runner at 6 m/s along +x, -x, +y, -y."""
        return np.array([[*RELIABILITY_BALL_M, vx, vy] for vx, vy in RELIABILITY_RUNS_MPS])

    def scene_poses(self, state: np.ndarray, t_s: float, end_m: np.ndarray) -> dict[str, Pose]:
        """The runner, on his straight run from the origin; the passer at the take-off point, turned to
        where the ball goes."""
        heading = math.atan2(end_m[1] - state[1], end_m[0] - state[0])
        return {
            RUNNER_BODY: Pose((float(state[3] * t_s), float(state[4] * t_s), 0.0)),
            PASSER_BODY: Pose(
                (float(state[0]), float(state[1]), 0.0), (math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2))
            ),
        }

    def kick_laws(self) -> dict[str, KickLaw]:
        return {"heuristic": spinless(pass_kicks)}

    def end_view(self, states: np.ndarray, outcome: Outcome) -> EndView:
        """(landing - destination) / |take-off - destination| in the ground plane: success is inside the
        circle of radius 0.05."""
        dest = runner_destination(states, outcome.t_f_s)
        rel = (outcome.end_pos_m - dest)[:, :2] / np.linalg.norm(states[:, :3] - dest, axis=1, keepdims=True)
        return EndView(
            points=rel,
            placed=np.ones(len(rel), dtype=bool),
            xlabel="(landing - runner) x / take-off distance",
            ylabel="(landing - runner) y / take-off distance",
            limits=((-0.5, 0.5), (-0.5, 0.5)),
        )

    def outlines(self, state: np.ndarray | None = None) -> tuple[Outline, ...]:
        return (Outline("circle", (0.0, 0.0), (SUCCESS_DELTA,)),)

    def outcome(self, states: Array, result: Flights, params: Params) -> Outcome:
        """Eqs. 35-41: delta against the runner's end position, unit time cost t_f / d_m,
        R1 = 14/9 (1 - delta^0.4) + 4/9 (1 - max(t_s - 0.055, 0)^0.15), as written."""
        xp = array_namespace(states)
        p0, end, t_f = states[:, 0:3], result.end_pos_m, result.t_f_s
        dest = runner_destination(states, t_f)
        delta = xp.linalg.norm(end - dest, axis=1) / xp.linalg.norm(p0 - dest, axis=1)
        d_m = xp.linalg.norm(p0, axis=1)
        t_s = t_f / d_m
        accuracy = ACCURACY_WEIGHT * (1.0 - delta**0.4)
        timing = TIME_WEIGHT * time_reward(t_s)
        event = xp.select(
            [result.event == Event.GROUND, result.event == Event.CEILING],
            [TaskEvent.GROUND, TaskEvent.CEILING],
            TaskEvent.TIMEOUT,
        )
        return Outcome(
            reward=accuracy + timing,
            terms={"accuracy": accuracy, "time": timing},
            success=(event == TaskEvent.GROUND) & (delta < SUCCESS_DELTA),
            event=event,
            end_pos_m=end,
            t_f_s=t_f,
            t_s_spm=t_s,
            delta=delta,
            params=params.as_dict(),
        )
