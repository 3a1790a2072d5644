"""What every task shares: states, the batched flight of (state, action) pairs, outcomes.

A task is the whole definition of one benchmark problem, in one module: its observation,
state sampler, events, reward and success, its reliability states, its seed key, the paper's
figures for it, its scene and the poses of the scene's moving bodies, its gymnasium page, its
hand-made kick laws and how plots show where its kicks end. Every registry of the package
(gymnasium ids, command-line choices, leaderboard, reproduction, plots, renders) is derived
from :data:`football_bench.tasks.TASKS`. A task knows nothing of RL libraries. The simulator
is an :class:`~football_bench.physics.Engine`, chosen by name.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from football_bench.physics import DEFAULT_AERO, Engine, FlightParams, FlightResult, Kicks, make_engine
from football_bench.tasks.action import action_to_kick, kick_to_action, mirror_actions
from football_bench.tasks.xp import Array, Flights, Params, array_namespace, is_tensor

if TYPE_CHECKING:
    import torch

    from football_bench.physics.torch_engine import TorchEngine

TIME_COST_REF_SPM: float = 0.055
"""t_0 of eqs. 40 and 48: the expected unit time cost [s/m]."""


class TaskEvent(IntEnum):
    """How a task's flight ended (evaluated on the ball centre)."""

    GROUND = 0
    CEILING = 1
    WALL = 2  #: crossed the wall plane in breach of the direction requirement (Chip)
    GOAL_PLANE = 3  #: crossed the goal plane y = 0 (Chip, Shot)
    TIMEOUT = 4  #: the flight-time guard (never expected)


def time_reward(t_s: Array) -> Array:
    """Eqs. 40 / 48: ``1 - max(t_s - t_0, 0)^0.15`` for unit time cost ``t_s`` [s/m] (an array or a tensor)."""
    xp = array_namespace(t_s)
    return 1.0 - xp.maximum(xp.asarray(t_s) - TIME_COST_REF_SPM, 0.0) ** 0.15


@dataclass(frozen=True)
class Outcome:
    """Outcomes of flights, every array of the same leading shape (``(n,)`` or ``(n, K)``): numpy arrays, or
    torch tensors on the engine's device from :meth:`Task.fly_tensors`.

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

    def _map(self, f: Callable[[np.ndarray], np.ndarray]) -> Outcome:
        return Outcome(
            f(self.reward),
            {k: f(v) for k, v in self.terms.items()},
            f(self.success),
            f(self.event),
            f(self.end_pos_m),
            f(self.t_f_s),
            f(self.t_s_spm),
            f(self.delta),
            {k: f(v) for k, v in self.params.items()},
            {k: f(v) for k, v in self.extras.items()},
        )

    def reshape(self, *shape: int) -> Outcome:
        """The same flights with leading shape ``shape`` (e.g. ``(n * K,)`` to ``(n, K)`` and back)."""
        lead = self.reward.ndim
        return self._map(lambda a: a.reshape(*shape, *a.shape[lead:]))

    def row(self, i: int) -> Outcome:
        """The flights of row ``i`` (leading shape ``(n, K)`` to ``(K,)``)."""
        return self._map(lambda a: a[i])

    def event_names(self) -> np.ndarray:
        names = np.array([e.name.lower() for e in TaskEvent])
        return names[self.event]


KickLaw = Callable[[np.ndarray], np.ndarray]
"""A hand-made kick law: observations ``(n, obs_dim)`` [SI units] to normalized actions ``(n, 6)``."""


def spinless(velocity: Callable[[np.ndarray], np.ndarray]) -> KickLaw:
    """The kick law of take-off velocities [m/s] ``velocity(obs)`` without spin."""

    def law(obs: np.ndarray) -> np.ndarray:
        vel = velocity(obs)
        return kick_to_action(vel, np.zeros_like(vel))

    return law


@dataclass(frozen=True)
class Pose:
    """Where a moving body of a task's scene is: position [m] and orientation (quaternion w, x, y, z)."""

    pos: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Outline:
    """A shape of a task's target in the plane its plots show ends in: a ``"circle"`` (``size``: its
    radius) centred at ``xy``, or a ``"rect"`` (``size``: width, height) with its lower left corner at ``xy``."""

    kind: str
    xy: tuple[float, float]
    size: tuple[float, ...]
    dashed: bool = False


@dataclass(frozen=True)
class EndView:
    """Where flights ended, as the task's plots show them against its target (the task draws nothing)."""

    points: np.ndarray
    """``(n, 2)``: each flight's end in the plot's plane."""
    placed: np.ndarray
    """``(n,)`` bool: the flights a landing plot places; it counts the others by event."""
    xlabel: str
    ylabel: str
    limits: tuple[tuple[float, float], tuple[float, float]] | None = None
    """The landing plot's axis limits (None: fitted to the points)."""
    unplaced: str = ""
    """How a landing plot names the flights it does not place."""


@dataclass(frozen=True)
class StateBreakdown:
    """A figure of each state to break test successes down by, in bins (a table of ``docs/results.md``)."""

    label: str
    """The table's first header cell, e.g. ``"side states (dr 1 or 3), x from"``."""
    values: np.ndarray
    """``(n,)``: the figure of each state; NaN for a state the table leaves out."""
    edges: np.ndarray
    """Bin edges: bin i holds ``edges[i] <= value < edges[i + 1]``."""


@functools.cache
def _engine(name: str, scene_xml: Path, aero: str) -> Engine:
    return make_engine(name, scene_xml=scene_xml, aero=aero)


class Task(ABC):
    """A one-kick task: state distribution, flight events, reward and success, and all the rest a
    benchmark task is (see the module docstring). A subclass sets the attributes below."""

    id: str
    """Versioned id ``<Name>-v<version>``; the name is its first part in lower case."""
    name: str
    """Short name: the command line's ``--task``, the leaderboard's and the runs' folder names."""
    version: int
    obs_names: tuple[str, ...]
    obs_low: np.ndarray
    obs_high: np.ndarray
    scene_xml: Path
    """The MJCF scene the MuJoCo engine flies in and the renderer draws."""
    seed_key: int
    """Keys the task's evaluation streams (``Seed.streams``): fixed forever, unique among the tasks."""
    reliability_labels: tuple[str, ...]
    """One label per reliability state (``reliability_states``), in their order."""
    doc: str
    """The task's page: the gymnasium environment's class docstring."""
    paper: Mapping[str, Mapping[str, float | None]] | None = None
    """The paper's figures by algorithm (``"IRRL"``: ``{"Re": ..., "R_r": ..., "t_a": ...}``, fractions and
    s/m, None where it gives none); None for a task the paper does not have."""

    @property
    def obs_dim(self) -> int:
        return len(self.obs_names)

    uniforms: int = 0
    """How many uniforms one state maps (``states_from_uniforms``); 0: the task draws its states itself."""

    def states_from_uniforms(self, u: Array) -> Array:
        """The states ``(n, obs_dim)`` [SI units] that the rows of uniforms ``u`` ``(n, uniforms)`` map to,
        on numpy arrays and torch tensors alike (``tasks.xp``)."""
        raise ValueError(
            f"{self.id} has no state map: give it `uniforms` and `states_from_uniforms` (or its own "
            "`sample_states`, which draws on the host only) to draw its states on a torch device."
        )

    def sample_states(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` states ``(n, obs_dim)`` [SI units] from the task's distribution."""
        return self.states_from_uniforms(rng.random((n, self.uniforms)))

    def sample_states_on(self, generator: torch.Generator, n: int) -> torch.Tensor:
        """``n`` states as a float64 tensor on ``generator``'s device, from its stream: the same seed on the
        same device gives the same states; the stream is torch's, not numpy's (other states than
        ``sample_states`` draws for the same seed)."""
        import torch

        self.states_from_uniforms(np.zeros((0, self.uniforms)))  # a task without a map says so here
        u = torch.rand((n, self.uniforms), generator=generator, dtype=torch.float64, device=generator.device)
        return self.states_from_uniforms(u)

    @abstractmethod
    def planes(self, states: Array) -> tuple[Array, np.ndarray]:
        """The planes y = c the engine must watch: ``(planes_y (n, P), stops (P,))``; ``planes_y`` on the
        states' device where they are a tensor."""

    @abstractmethod
    def outcome(self, states: Array, result: Flights, params: Params) -> Outcome:
        """Events, reward terms and success of flights ``result`` from ``states`` (one row each): numpy
        arrays, or tensors for the torch engine's ``fly_tensors`` (the outcome is then tensors on their
        device, equal to the numpy one to float64 rounding)."""

    @abstractmethod
    def reliability_states(self) -> np.ndarray:
        """SPEC §7's reliability states ``(len(reliability_labels), obs_dim)``, each flown 200 times."""

    @abstractmethod
    def end_view(self, states: np.ndarray, outcome: Outcome) -> EndView:
        """Where the flights of ``outcome`` (one per row of ``states``, shape ``(n,)``) ended, for plots."""

    def outlines(self, state: np.ndarray | None = None) -> tuple[Outline, ...]:
        """The target's shapes in the plane of ``end_view``; with ``state``, that state's own parts too."""
        return ()

    def scene_poses(self, state: np.ndarray, t_s: float, end_m: np.ndarray) -> dict[str, Pose]:
        """The poses of the scene's mocap bodies (by body name) at flight time ``t_s`` from ``state``, for a
        flight that ends at ``end_m`` [m] (a body may react to the kick). None move: ``{}``."""
        return {}

    def kick_laws(self) -> dict[str, KickLaw]:
        """The task's hand-made kick laws by name (``"heuristic"``: the vacuum-ballistic reference agent);
        the agents of ``football_bench.kicks`` and a training config's ``start_agent`` name them."""
        return {}

    def breakdown(self, states: np.ndarray) -> StateBreakdown | None:
        """A figure of the states to break test successes down by (``docs/results.md``); None: no table."""
        return None

    def fold(self, states: Array) -> tuple[Array, Array]:
        """The states with those of one side mirrored onto the other in the plane x = 0, and which were
        mirrored, for a task whose state distribution, rules and reward are symmetric under that mirror
        (a mirrored state with the mirrored kick, ``mirror_actions``, scores the same, flight for flight).
        Numpy arrays or tensors (on their device)."""
        raise ValueError(f"{self.id} has no mirror fold in this suite; train it with mirror = false.")

    def act_folded(self, act: Callable[[np.ndarray], np.ndarray], states: np.ndarray) -> np.ndarray:
        """``act``'s kicks for the folded ``states``, mirrored back where the states were: a policy of one
        side of the fold acting on both."""
        folded, mirrored = self.fold(states)
        return mirror_actions(act(folded.astype(np.float32)), mirrored)

    def own_copy(self, states: Array) -> Array:
        """A copy of ``states`` to change: checked float64 numpy (``check_states``), or a tensor's clone."""
        return states.clone() if is_tensor(states) else self.check_states(states).copy()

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

    def engine(self, engine: Engine | str = "fast", aero: str = DEFAULT_AERO) -> Engine:
        """An engine by name flying aerodynamic model ``aero`` (built once per process, on this task's scene
        for MuJoCo), or as given."""
        return _engine(engine, self.scene_xml, aero) if isinstance(engine, str) else engine

    def kicks(
        self, states: np.ndarray, actions: np.ndarray, rng: np.random.Generator, repeats: int = 1
    ) -> tuple[np.ndarray, Kicks]:
        """What :meth:`fly` hands the engine: every (state, action) pair ``repeats`` times (pair-major) as a
        kick with fresh physical parameters drawn from ``rng`` and the task's planes; and the states, repeated
        to match (what :meth:`outcome` takes with the flights)."""
        s = self.check_states(states)
        vel, spin = action_to_kick(actions)
        if vel.shape[0] != s.shape[0]:
            raise ValueError(f"{vel.shape[0]} actions for {s.shape[0]} states; pass one action per state.")
        if repeats < 1:
            raise ValueError(f"repeats={repeats} must be >= 1.")
        s_rep = np.repeat(s, repeats, axis=0)
        params = FlightParams.sample(rng, s_rep.shape[0])
        planes_y, stops = self.planes(s_rep)
        vel_rep, spin_rep = np.repeat(vel, repeats, axis=0), np.repeat(spin, repeats, axis=0)
        return s_rep, Kicks.make(s_rep[:, 0:3], vel_rep, spin_rep, params, planes_y, stops)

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
        s_rep, kicks = self.kicks(states, actions, rng, repeats)
        result = self.engine(engine).fly_kicks(kicks, record)
        return self.outcome(s_rep, result, kicks.params).reshape(len(kicks) // repeats, repeats), result

    def fly_tensors(
        self,
        states: torch.Tensor,
        actions: torch.Tensor,
        generator: torch.Generator,
        engine: TorchEngine,
        repeats: int = 1,
    ) -> Outcome:
        """:meth:`fly` on tensors of ``engine``'s device, all on it: states ``(n, obs_dim)`` and actions
        ``(n, 6)`` (float64), parameters drawn from ``generator`` (torch's stream). Returns the outcome
        as tensors of shape ``(n, repeats)``."""
        if repeats < 1:
            raise ValueError(f"repeats={repeats} must be >= 1.")
        if states.ndim != 2 or states.shape[1] != self.obs_dim or actions.shape != (states.shape[0], 6):
            raise ValueError(
                f"{self.id} takes states (n, {self.obs_dim}) and actions (n, 6); got {tuple(states.shape)} "
                f"and {tuple(actions.shape)}."
            )
        n = states.shape[0]
        s_rep = states.repeat_interleave(repeats, dim=0)
        vel, spin = (k.repeat_interleave(repeats, dim=0) for k in action_to_kick(actions))
        params = engine.sample_params(generator, n * repeats)
        planes_y, stops = self.planes(s_rep)
        flights = engine.fly_tensors(s_rep[:, 0:3], vel, spin, params.packed(), planes_y, [bool(s) for s in stops])
        return self.outcome(s_rep, flights, params).reshape(n, repeats)
