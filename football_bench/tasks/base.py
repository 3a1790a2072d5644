"""What every task shares: states, the batched flight of (state, action) pairs, outcomes.

A task knows states, events, rewards and success; it knows nothing of RL libraries. The
simulator is an :class:`~football_bench.physics.Engine`, chosen by name.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path

import numpy as np

from football_bench.physics import Engine, FlightParams, FlightResult, make_engine
from football_bench.tasks.action import action_to_kick, mirror_actions

TIME_COST_REF_SPM: float = 0.055
"""t_0 of eqs. 40 and 48: the expected unit time cost [s/m]."""


class TaskEvent(IntEnum):
    """How a task's flight ended (evaluated on the ball centre)."""

    GROUND = 0
    CEILING = 1
    WALL = 2  #: crossed the wall plane in breach of the direction requirement (Chip)
    GOAL_PLANE = 3  #: crossed the goal plane y = 0 (Chip, Shot)
    TIMEOUT = 4  #: the flight-time guard (never expected)


def time_reward(t_s: np.ndarray) -> np.ndarray:
    """Eqs. 40 / 48: ``1 - max(t_s - t_0, 0)^0.15`` for unit time cost ``t_s`` [s/m]."""
    return 1.0 - np.maximum(np.asarray(t_s) - TIME_COST_REF_SPM, 0.0) ** 0.15


@dataclass(frozen=True)
class Outcome:
    """Outcomes of flights, every array of the same leading shape (``(n,)`` or ``(n, K)``).

    ``reward`` equals the sum of ``terms`` (each term is zero where its branch is not taken).
    """

    reward: np.ndarray
    terms: dict[str, np.ndarray]
    success: np.ndarray
    event: np.ndarray
    end_pos_m: np.ndarray
    t_f_s: np.ndarray
    t_s_spm: np.ndarray
    """Unit time cost t_s [s/m] (eq. 39; Chip: t_f / d_d)."""
    delta: np.ndarray
    """Relative distance to the destination (eqs. 35-37)."""
    params: dict[str, np.ndarray] = field(default_factory=dict)
    """The sampled physical parameters of each flight."""
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    """Task-specific figures of each flight (Shot: the keeper margin [m]), passed on in ``info``."""

    def reshape(self, *shape: int) -> Outcome:
        """The same flights with leading shape ``shape`` (e.g. ``(n * K,)`` to ``(n, K)`` and back)."""
        lead = self.reward.ndim

        def r(a: np.ndarray) -> np.ndarray:
            return a.reshape(*shape, *a.shape[lead:])

        return Outcome(
            r(self.reward),
            {k: r(v) for k, v in self.terms.items()},
            r(self.success),
            r(self.event),
            r(self.end_pos_m),
            r(self.t_f_s),
            r(self.t_s_spm),
            r(self.delta),
            {k: r(v) for k, v in self.params.items()},
            {k: r(v) for k, v in self.extras.items()},
        )

    def event_names(self) -> np.ndarray:
        names = np.array([e.name.lower() for e in TaskEvent])
        return names[self.event]


@functools.cache
def _engine(name: str, scene_xml: Path) -> Engine:
    return make_engine(name) if name == "fast" else make_engine(name, scene_xml=scene_xml)


class Task(ABC):
    """A one-kick task: state distribution, flight events, reward and success."""

    id: str
    """Versioned id, e.g. ``"Pass-v0"``."""
    name: str
    version: int
    obs_names: tuple[str, ...]
    obs_low: np.ndarray
    obs_high: np.ndarray
    scene_xml: Path

    @property
    def obs_dim(self) -> int:
        return len(self.obs_names)

    @abstractmethod
    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` states ``(n, obs_dim)`` [SI units] from the task's distribution."""

    @abstractmethod
    def planes(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The planes y = c the engine must watch: ``(planes_y (n, P), stops (P,))``."""

    @abstractmethod
    def outcome(self, states: np.ndarray, result: FlightResult, params: FlightParams) -> Outcome:
        """Events, reward terms and success of flights ``result`` from ``states`` (one row each)."""

    def fold(self, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The states with those of one side mirrored onto the other in the plane x = 0, and which were
        mirrored, for a task whose state distribution, rules and reward are symmetric under that mirror
        (a mirrored state with the mirrored kick, ``mirror_actions``, scores the same, flight for flight)."""
        raise ValueError(f"{self.id} has no mirror fold in this suite; train it with mirror = false.")

    def act_folded(self, act: Callable[[np.ndarray], np.ndarray], states: np.ndarray) -> np.ndarray:
        """``act``'s kicks for the folded ``states``, mirrored back where the states were: a policy of one
        side of the fold acting on both."""
        folded, mirrored = self.fold(states)
        return mirror_actions(act(folded.astype(np.float32)), mirrored)

    def check_states(self, states: np.ndarray) -> np.ndarray:
        """``states`` as float64 ``(n, obs_dim)``, or a ``ValueError`` saying what is wrong."""
        arr = np.asarray(states, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.obs_dim:
            raise ValueError(
                f"{self.id} states have shape {np.shape(states)}; expected (n, {self.obs_dim}): {self.obs_names}."
            )
        if not np.all(np.isfinite(arr)):
            row, col = np.argwhere(~np.isfinite(arr))[0]
            raise ValueError(f"{self.id} state[{row}] {self.obs_names[col]} is {arr[row, col]}; states must be finite.")
        return arr

    def engine(self, engine: Engine | str = "fast") -> Engine:
        """An engine by name (built once per process, on this task's scene for MuJoCo) or as given."""
        return _engine(engine, self.scene_xml) if isinstance(engine, str) else engine

    def fly(
        self,
        states: np.ndarray,
        actions: np.ndarray,
        rng: np.random.Generator,
        repeats: int = 1,
        engine: Engine | str = "fast",
        record: bool = False,
    ) -> tuple[Outcome, FlightResult]:
        """Fly every (state, action) pair ``repeats`` times with fresh physical parameters.

        Returns the outcome with arrays of shape ``(n, repeats)`` (rewards, success flags,
        events, end points, flight times, unit time costs, deltas, parameters) and the raw
        flights (``n * repeats`` rows, pair-major). Parameters are drawn from ``rng``.
        """
        s = self.check_states(states)
        vel, spin = action_to_kick(actions)
        if vel.shape[0] != s.shape[0]:
            raise ValueError(f"{vel.shape[0]} actions for {s.shape[0]} states; pass one action per state.")
        if repeats < 1:
            raise ValueError(f"repeats={repeats} must be >= 1.")
        n = s.shape[0]
        s_rep = np.repeat(s, repeats, axis=0)
        params = FlightParams.sample(rng, n * repeats)
        planes_y, stops = self.planes(s_rep)
        result = self.engine(engine).fly(
            s_rep[:, 0:3],
            np.repeat(vel, repeats, axis=0),
            np.repeat(spin, repeats, axis=0),
            params,
            planes_y_m=planes_y,
            plane_stops=stops,
            record=record,
        )
        return self.outcome(s_rep, result, params).reshape(n, repeats), result
