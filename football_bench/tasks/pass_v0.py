"""``Pass-v0``: pass the ball to a player who runs while it flies (paper Scenario 1, SPEC §4).

The runner starts at the origin and runs at constant velocity ``(v_mx, v_my)`` until the
ball lands. The destination is where the runner is then, ``(v_mx t_f, v_my t_f, 0)``: it
depends on the flight time and is never shown to the agent.

Pieces: :meth:`PassTask.sample_states` (initialize), the state itself is the observation,
:meth:`PassTask.outcome` (events, reward and success).
"""

from __future__ import annotations

import numpy as np

from football_bench import constants as K
from football_bench.physics import Event, FlightParams, FlightResult
from football_bench.tasks.base import Outcome, Task, TaskEvent, time_reward

DISTANCE_RANGE_M = (5.0, 30.0)
MAX_RUNNER_SPEED_MPS = 10.0
SUCCESS_DELTA = 0.05
ACCURACY_WEIGHT = 14.0 / 9.0
TIME_WEIGHT = 4.0 / 9.0


def runner_destination(states: np.ndarray, t_f_s: np.ndarray) -> np.ndarray:
    """Where the runner is when the ball's flight ends, ``(n, 3)`` [m]."""
    return np.column_stack([states[:, 3] * t_f_s, states[:, 4] * t_f_s, np.zeros_like(t_f_s)])


class PassTask(Task):
    id = "Pass-v0"
    name = "pass"
    version = 0
    obs_names = ("x0", "y0", "z0", "v_mx", "v_my")
    obs_low = np.array([-30.0, -30.0, 0.0, -10.0, -10.0])
    obs_high = np.array([30.0, 30.0, 12.0, 10.0, 10.0])  # z0: any height under the ceiling; v0 draws 0
    scene_xml = K.SCENE_PASS_XML

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Take-off at distance d_m ~ U[5, 30] m in a uniform direction, z0 = 0; runner speed
        10 sqrt(U) m/s (uniform over the disc of radius 10 m/s) in a uniform direction.
        Each state maps one row of four uniforms (d_m, its direction, U, the runner's
        direction), so the first m states of any draw of n >= m are the same."""
        u = rng.random((n, 4))
        d = DISTANCE_RANGE_M[0] + (DISTANCE_RANGE_M[1] - DISTANCE_RANGE_M[0]) * u[:, 0]
        theta = 2.0 * np.pi * u[:, 1]
        speed = MAX_RUNNER_SPEED_MPS * np.sqrt(u[:, 2])
        phi = 2.0 * np.pi * u[:, 3]
        return np.column_stack(
            [d * np.cos(theta), d * np.sin(theta), np.zeros(n), speed * np.cos(phi), speed * np.sin(phi)]
        )

    def planes(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((states.shape[0], 0)), np.zeros(0, dtype=bool)

    def outcome(self, states: np.ndarray, result: FlightResult, params: FlightParams) -> Outcome:
        """Eqs. 35-41: delta against the runner's end position, unit time cost t_f / d_m,
        R1 = 14/9 (1 - delta^0.4) + 4/9 (1 - max(t_s - 0.055, 0)^0.15), as written."""
        p0, end, t_f = states[:, 0:3], result.end_pos_m, result.t_f_s
        dest = runner_destination(states, t_f)
        delta = np.linalg.norm(end - dest, axis=1) / np.linalg.norm(p0 - dest, axis=1)
        d_m = np.linalg.norm(p0, axis=1)
        t_s = t_f / d_m
        accuracy = ACCURACY_WEIGHT * (1.0 - delta**0.4)
        timing = TIME_WEIGHT * time_reward(t_s)
        event = np.select(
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
