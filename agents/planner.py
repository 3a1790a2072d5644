"""Model-based ceiling: plans every state's kick on the simulator itself.

Not a learning agent. For each state, a multi-start cross-entropy search over the 6-D action
maximizes the success rate over freshly sampled physical parameters (plus a small share of the
mean reward to break ties, which also prefers quicker flights). It tells how high Re and R_r can
go under the benchmark's uncertainty, and a trained agent is judged against it.

Search, per state: a screen of 1,024 candidates x 8 parameter draws (the starting kicks, candidates
around them and uniform ones); cross-entropy searches from the 3 best candidates that lie apart
(2 iterations of 64 candidates x 8 draws, then 4 of 48 x 24, 8 elites; the same draws for every
candidate of an iteration); the best of the 3 results over 96 fresh draws. The starting kicks:
the vacuum-ballistic heuristic's and, for Chip, 16 kicks past either edge of the wall, curled
back towards the goal by sidespin (elevation, speed and a topspin tilt of the spin axis on a
grid), 8 slow curled lobs to either side, over the wall's corner (steeper and slower: a trained
agent found this family, the edge curls missed it), and the kick of the IRRL reference agent
(``agents/weights/irrl_chip.pt``): the search is then at least about as good as the best learner,
and what it adds says how much planning each state on the simulator gains over it. Chip's success
landscape has several separate optima per state (over the wall, around either edge with more or
less lift); a single search from one start settles in the nearest. For Shot the starts are the
heuristic's kick, straight kicks through points near either post, low and high, at two speeds
(``SHOTS``), and the IRRL reference agent's kick (``agents/weights/irrl_shot.pt``).
Each state seeds its own generator from its observation, so the kick does not depend on the batch.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from football_bench.algorithms.policy import weights_agent
from football_bench.physics import FlightParams
from football_bench.tasks import action_to_kick, get_task, kick_to_action
from football_bench.tasks.shot_v0 import through_goal_line

SCREEN = (1024, 8)
"""(candidates, parameter draws) of the first, wide screen."""
RESTARTS = 3
SEPARATION = 0.3
"""Restarts begin from the best screened candidates at least this far apart (action units, L2)."""
REFINE = [(64, 8)] * 2 + [(48, 24)] * 4
"""(candidates, parameter draws) per cross-entropy iteration of each restart."""
FINAL_DRAWS = 96
ELITES = 8
INIT_STD = np.array([0.1, 0.1, 0.1, 0.2, 0.2, 0.2])
"""Spread of the screen's candidates around each start [action units]."""
REFINE_STD = 0.5 * INIT_STD
MIN_STD = 0.005
CHUNK = 200
CURL_EDGE_M = 3.6
"""Curled kicks aim this far beside the wall's centre (its half-width is 3 m)."""
CURL_SPIN_RADPS = 62.0
CURLS = [(el, speed, tilt) for el in (10.0, 20.0) for speed in (25.0, 28.0) for tilt in (0.0, 30.0)]
"""Curled starting kicks per side: (elevation [deg], speed [m/s], tilt of the spin axis from the vertical
towards topspin [deg])."""
LOBS = [(el, speed, off) for el in (25.0, 35.0) for speed in (19.0, 23.0) for off in (20.0, 26.0)]
"""Slow curled lobs per side, over the wall's corner and back: (elevation [deg], speed [m/s], azimuth off
the line to the goal centre [deg]), with full sidespin about the vertical."""


SHOTS = [(x, z, speed) for x in (-3.3, -2.5, 2.5, 3.3) for z in (0.4, 2.0) for speed in (28.0, 34.0)]
"""Shot starting kicks: straight vacuum kicks through the goal-line point (x [m], z [m]) at a speed [m/s]
(low solution), without spin."""

LEARNED_STARTS = {"chip": "irrl_chip.pt", "shot": "irrl_shot.pt"}
"""Per task, the trained reference agent (``weights/``) whose kick is one more start."""


class Agent:
    name = "planner"
    category = "model-based"
    success_weight = 1.0
    reward_weight = 0.1
    """The search maximizes ``success_weight * success rate + reward_weight * mean reward``."""
    learned_start = True
    """Start from the trained reference agent's kick too (``LEARNED_STARTS``)."""

    def __init__(self, spec) -> None:
        self.task = get_task(spec.task_id)
        self.straight = self.task.kick_laws()["heuristic"]
        self.engine = self.task.engine("fast")
        self.learned = None
        if self.learned_start and self.task.name in LEARNED_STARTS:
            weights = Path(__file__).with_name("weights") / LEARNED_STARTS[self.task.name]
            self.learned = weights_agent(weights, name="irrl")(spec)

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        return np.concatenate([self._plan(obs[i : i + CHUNK]) for i in range(0, len(obs), CHUNK)]).astype(np.float32)

    def _plan(self, obs: np.ndarray) -> np.ndarray:
        n = len(obs)
        rngs = [
            np.random.default_rng(int.from_bytes(hashlib.sha256(row.tobytes()).digest()[:8], "little"))
            for row in obs.astype(np.float32)
        ]
        screened, score = self._screen(obs, rngs)
        mean = np.stack([_apart(c, s) for c, s in zip(screened, score, strict=True)]).reshape(n * RESTARTS, 6)
        std = np.tile(REFINE_STD, (len(mean), 1))
        rows = np.repeat(obs, RESTARTS, axis=0)
        row_rngs = [child for g in rngs for child in g.spawn(RESTARTS)]
        for population, draws in REFINE:
            noise = np.stack([g.normal(size=(population, 6)) for g in row_rngs])
            cand = np.clip(mean[:, None] + std[:, None] * noise, -1, 1)
            cand[:, 0] = mean  # the current mean races too
            score = self._score(rows, cand, [FlightParams.sample(g, draws) for g in row_rngs])
            elite = np.take_along_axis(cand, np.argsort(-score, axis=1)[:, :ELITES, None], axis=1)
            mean = elite.mean(axis=1)
            std = np.maximum(elite.std(axis=1), MIN_STD)
        finals = mean.reshape(n, RESTARTS, 6)
        score = self._score(obs, finals, [FlightParams.sample(g, FINAL_DRAWS) for g in rngs])
        return finals[np.arange(n), np.argmax(score, axis=1)]

    def _screen(self, obs: np.ndarray, rngs: list[np.random.Generator]) -> tuple[np.ndarray, np.ndarray]:
        """The starts, candidates around them and uniform ones over the whole action space, scored."""
        starts = self._starts(obs)
        population, draws = SCREEN
        k = population // 2 // starts.shape[1]
        noise = np.stack([g.normal(size=(k * starts.shape[1], 6)) for g in rngs])
        around = np.repeat(starts, k, axis=1) + INIT_STD * noise
        uniform = np.stack([g.uniform(-1, 1, (population - around.shape[1], 6)) for g in rngs])
        cand = np.clip(np.concatenate([around, uniform], axis=1), -1, 1)
        cand[:, : starts.shape[1]] = starts
        return cand, self._score(obs, cand, [FlightParams.sample(g, draws) for g in rngs])

    def _score(self, obs: np.ndarray, cand: np.ndarray, params: list[FlightParams]) -> np.ndarray:
        """Success rate (+ a share of the mean reward) of every candidate over the state's draws.
        Common random numbers: all candidates of a state meet the same parameter draws."""
        n, population, draws = cand.shape[0], cand.shape[1], len(params[0])
        states = np.repeat(obs, population * draws, axis=0)
        tiled = FlightParams(
            *(
                np.concatenate([np.tile(getattr(p, f), population) for p in params])
                for f in ("air_density_kgpm3", "mass_kg", "radius_m", "ball_type")
            )
        )
        v, w = action_to_kick(np.repeat(cand.reshape(-1, 6), draws, axis=0))
        planes, stops = self.task.planes(states)
        flights = self.engine.fly(states[:, :3], v, w, tiled, planes_y_m=planes, plane_stops=stops)
        outcome = self.task.outcome(states, flights, tiled).reshape(n, population, draws)
        return self.success_weight * outcome.success.mean(axis=2) + self.reward_weight * outcome.reward.mean(axis=2)

    def _starts(self, obs: np.ndarray) -> np.ndarray:
        """Initial kicks: the straight vacuum-ballistic one and, for Chip, the grid of kicks past either
        edge of the wall with sidespin that curls them back towards the goal."""
        starts = [self.straight(obs)]
        if self.learned is not None:  # one state at a time: a network's float sums depend on the batch
            rows = obs.astype(np.float32)
            starts.append(np.concatenate([self.learned.act(rows[i : i + 1]) for i in range(len(rows))]).astype(float))
        if self.task.name == "chip":
            goal_az = np.arctan2(-obs[:, 1], -obs[:, 0])
            for side in (-1.0, 1.0):
                edge = np.column_stack([obs[:, 4] + side * CURL_EDGE_M, obs[:, 5]]) - obs[:, 0:2]
                heading = edge / np.linalg.norm(edge, axis=1, keepdims=True)
                topspin_axis = np.column_stack([-heading[:, 1], heading[:, 0], np.zeros(len(obs))])
                for elevation_deg, speed_mps, tilt_deg in CURLS:
                    el, tilt = np.radians(elevation_deg), np.radians(tilt_deg)
                    v = speed_mps * np.column_stack([np.cos(el) * heading, np.full(len(obs), np.sin(el))])
                    w = CURL_SPIN_RADPS * (np.sin(tilt) * topspin_axis + [0.0, 0.0, side * np.cos(tilt)])
                    starts.append(kick_to_action(v, w))
                for elevation_deg, speed_mps, off_deg in LOBS:
                    az, el = goal_az + side * np.radians(off_deg), np.radians(elevation_deg)
                    v = speed_mps * np.column_stack(
                        [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.full(len(obs), np.sin(el))]
                    )
                    w = np.zeros_like(v)
                    w[:, 2] = -side * CURL_SPIN_RADPS
                    starts.append(kick_to_action(v, w))
        if self.task.name == "shot":
            for x, z, speed in SHOTS:
                vel = through_goal_line(obs[:, 0:2], x, z, speed)
                starts.append(kick_to_action(vel, np.zeros_like(vel)))
        return np.stack(starts, axis=1)


def _apart(cand: np.ndarray, score: np.ndarray) -> np.ndarray:
    """The ``RESTARTS`` best candidates each at least ``SEPARATION`` from the better ones (the next best
    fill in when too few are)."""
    order = np.argsort(-score)
    chosen: list[int] = []
    for i in order:
        if all(np.linalg.norm(cand[i] - cand[j]) > SEPARATION for j in chosen):
            chosen.append(i)
            if len(chosen) == RESTARTS:
                return cand[chosen]
    rest = [i for i in order if i not in chosen]
    return cand[chosen + rest[: RESTARTS - len(chosen)]]
