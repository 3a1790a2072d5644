"""Model-based ceiling: plans every state's kick on the simulator itself.

Not a learning agent. For each state, a cross-entropy search over the 6-D action maximizes
the success rate over freshly sampled physical parameters (plus a small share of the mean
reward to break ties, which also prefers quicker flights). It tells how high Re and R_r can
go under the benchmark's uncertainty, and a trained agent is judged against it.

Search: a first, wide iteration of 256 candidates (around the vacuum-ballistic heuristic's
kick and, for Chip, two curled kicks past either edge of the wall, plus uniform ones), then
11 iterations narrowing onto 64 candidates x 24 parameter draws (the same draws for every
candidate of an iteration), 8 elites. Each state
seeds its own generator from its observation, so the kick does not depend on the batch.
"""

from __future__ import annotations

import hashlib
import importlib.util
from pathlib import Path

import numpy as np

from football_bench.physics import FlightParams
from football_bench.tasks import action_to_kick, get_task, kick_to_action


def _heuristic():
    """The sibling heuristic agent's module (loaded by path: ``agents/`` is not a package on sys.path)."""
    spec = importlib.util.spec_from_file_location(
        "football_bench_agents_heuristic", Path(__file__).with_name("heuristic.py")
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


SCHEDULE = [(256, 4)] + [(96, 8)] * 3 + [(64, 24)] * 7
"""(candidates, parameter draws) per iteration: explore wide and cheap first, then refine."""
ELITES = 8
INIT_STD = np.array([0.15, 0.15, 0.15, 0.3, 0.3, 0.3])
MIN_STD = 0.005
CHUNK = 200
CURL_EDGE_M = 3.6
CURL_ELEVATION_DEG = 10.0
CURL_SPEED_MPS = 25.0
CURL_SPIN_RADPS = 50.0


class Agent:
    name = "planner"
    category = "model-based"
    success_weight = 1.0
    reward_weight = 0.1
    """The search maximizes ``success_weight * success rate + reward_weight * mean reward``."""

    def __init__(self, spec) -> None:
        self.task = get_task(spec.task_id)
        heuristic = _heuristic()
        self.straight = heuristic.pass_kicks if self.task.name == "pass" else heuristic.chip_kicks
        self.engine = self.task.engine("fast")

    def act(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float64)
        return np.concatenate([self._plan(obs[i : i + CHUNK]) for i in range(0, len(obs), CHUNK)]).astype(np.float32)

    def _plan(self, obs: np.ndarray) -> np.ndarray:
        n = len(obs)
        rngs = [
            np.random.default_rng(int.from_bytes(hashlib.sha256(row.tobytes()).digest()[:8], "little"))
            for row in obs.astype(np.float32)
        ]
        starts = self._starts(obs)
        mean, std = starts[:, 0], np.tile(INIT_STD, (n, 1))
        for it, (population, draws) in enumerate(SCHEDULE):
            noise = np.stack([g.normal(size=(population, 6)) for g in rngs])
            if it == 0:
                # Around each start, plus uniform candidates over the whole action space.
                k = population // 2 // starts.shape[1]
                around = np.repeat(starts, k, axis=1) + INIT_STD * noise[:, : k * starts.shape[1]]
                uniform = np.stack([g.uniform(-1, 1, (population - around.shape[1], 6)) for g in rngs])
                cand = np.concatenate([around, uniform], axis=1)
                cand[:, : starts.shape[1]] = starts
            else:
                cand = mean[:, None] + std[:, None] * noise
                cand[:, 0] = mean  # the current mean races too
            cand = np.clip(cand, -1, 1)
            score = self._score(obs, cand, [FlightParams.sample(g, draws) for g in rngs])
            elite = np.take_along_axis(cand, np.argsort(-score, axis=1)[:, :ELITES, None], axis=1)
            mean = elite.mean(axis=1)
            std = np.maximum(elite.std(axis=1), MIN_STD)
        return mean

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
        """Initial kicks: the straight vacuum-ballistic one and, for Chip, a kick past either edge
        of the wall with sidespin that curls it back towards the goal."""
        vel = self.straight(obs)
        starts = [kick_to_action(vel, np.zeros_like(vel))]
        if self.task.name == "chip":
            for side in (-1.0, 1.0):
                edge = np.column_stack([obs[:, 4] + side * CURL_EDGE_M, obs[:, 5]]) - obs[:, 0:2]
                heading = edge / np.linalg.norm(edge, axis=1, keepdims=True)
                el = np.radians(CURL_ELEVATION_DEG)
                v = np.column_stack(
                    [CURL_SPEED_MPS * np.cos(el) * heading, np.full(len(obs), CURL_SPEED_MPS * np.sin(el))]
                )
                w = np.column_stack([np.zeros((len(obs), 2)), np.full(len(obs), side * CURL_SPIN_RADPS)])
                starts.append(kick_to_action(v, w))
        return np.stack(starts, axis=1)
