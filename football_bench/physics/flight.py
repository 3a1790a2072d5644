"""What both engines take and return: kicks, planes to watch, and flight results."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from football_bench.physics import constants as C
from football_bench.physics.aero import DEFAULT_AERO, aero_code
from football_bench.physics.params import FlightParams
from football_bench.physics.validate import as_vectors

DEFAULT_TIMESTEP_S: float = 0.02
"""RK4 step of both engines; landing points agree with DOP853 at 1e-10 to well under 1 cm."""


@dataclass(frozen=True)
class Kicks:
    """``n`` validated kicks: take-off states, flight parameters and the planes y = c to watch.

    ``planes_y_m[i, k]`` is plane ``k``'s y for flight ``i``; a plane with ``plane_stops[k]``
    ends the flight when crossed, any other is only reported (its first crossing).
    """

    pos0_m: np.ndarray
    vel0_mps: np.ndarray
    omega0_radps: np.ndarray
    params: FlightParams
    planes_y_m: np.ndarray
    plane_stops: np.ndarray

    @classmethod
    def make(
        cls,
        pos0_m: np.ndarray,
        vel0_mps: np.ndarray,
        omega0_radps: np.ndarray,
        params: FlightParams,
        planes_y_m: np.ndarray | None = None,
        plane_stops: Sequence[bool] = (),
    ) -> Kicks:
        pos = as_vectors("pos0_m", pos0_m)
        n = pos.shape[0]
        vel = as_vectors("vel0_mps", vel0_mps, n)
        omega = as_vectors("omega0_radps", omega0_radps, n)
        if not isinstance(params, FlightParams) or len(params) != n:
            got = len(params) if isinstance(params, FlightParams) else type(params).__name__
            raise ValueError(f"params must be FlightParams for {n} flights; got {got}.")
        stops = np.asarray(plane_stops, dtype=np.bool_).reshape(-1)
        planes = np.zeros((n, stops.size)) if planes_y_m is None else np.asarray(planes_y_m, dtype=np.float64)
        if planes.ndim == 1:
            planes = np.broadcast_to(planes, (n, planes.size))
        if planes.shape != (n, stops.size):
            raise ValueError(
                f"planes_y_m has shape {planes.shape}; expected ({n}, {stops.size}): "
                "one y per flight for each entry of plane_stops."
            )
        if not np.all(np.isfinite(planes)):
            raise ValueError("planes_y_m contains NaN or inf; every plane needs a finite y.")
        return cls(pos, vel, omega, params, np.ascontiguousarray(planes), stops)

    def __len__(self) -> int:
        return self.pos0_m.shape[0]


@dataclass(frozen=True)
class FlightResult:
    """Outcome of ``n`` flights. Times in s, positions in m, velocities in m/s.

    ``end_state`` holds position, velocity and world-frame spin at the end (see the
    ``end_*`` properties). ``event`` holds :class:`~football_bench.physics.events.Event` codes and ``plane`` the
    stopping plane's index (-1 otherwise). ``cross_t_s[i, k]`` / ``cross_pos_m[i, k]`` are the
    first crossing of reported plane ``k`` before the end (NaN if none). ``trajectories``, when
    recorded, holds one ``(T_i, 4)`` array of ``(t, x, y, z)`` per flight, ending at the event.
    """

    event: np.ndarray
    plane: np.ndarray
    t_f_s: np.ndarray
    end_state: np.ndarray
    cross_t_s: np.ndarray
    cross_pos_m: np.ndarray
    trajectories: list[np.ndarray] | None = None

    def __len__(self) -> int:
        return self.t_f_s.shape[0]

    @property
    def end_pos_m(self) -> np.ndarray:
        """Ball centre at the end [m], ``(n, 3)``."""
        return self.end_state[:, 0:3]

    @property
    def end_vel_mps(self) -> np.ndarray:
        """Velocity at the end [m/s], ``(n, 3)``."""
        return self.end_state[:, 3:6]

    @property
    def end_omega_radps(self) -> np.ndarray:
        """Spin at the end, world frame [rad/s], ``(n, 3)``."""
        return self.end_state[:, 6:9]

    def with_trajectories(self, trajectories: list[np.ndarray]) -> FlightResult:
        return replace(self, trajectories=trajectories)


def empty_result(n: int, n_planes: int) -> FlightResult:
    """Result arrays to be filled in by an engine."""
    return FlightResult(
        event=np.full(n, -1, dtype=np.int8),
        plane=np.full(n, -1, dtype=np.int64),
        t_f_s=np.full(n, np.nan),
        end_state=np.full((n, 9), np.nan),
        cross_t_s=np.full((n, n_planes), np.nan),
        cross_pos_m=np.full((n, n_planes, 3), np.nan),
    )


class Engine(ABC):
    """Flies batches of kicks under the paper's model (or another aerodynamic model, ``aero``); subclasses
    differ in how they integrate."""

    name: str
    in_scene: ClassVar[bool] = False
    """Whether the engine flies in an MJCF scene (and so takes ``scene_xml=``)."""

    def __init__(
        self, timestep_s: float = DEFAULT_TIMESTEP_S, ceiling_m: float = C.CEILING_Z_M, aero: str = DEFAULT_AERO
    ) -> None:
        if not (np.isfinite(timestep_s) and 0 < timestep_s <= 0.1):
            raise ValueError(f"timestep_s={timestep_s} must be in (0, 0.1] s.")
        self.timestep_s = float(timestep_s)
        self.ceiling_m = float(ceiling_m)
        self.max_steps = int(np.ceil(C.FLIGHT_TIME_CAP_S / self.timestep_s - 1e-9))
        self.aero_code = aero_code(aero)
        self.aero = aero
        """The aerodynamic model flown (a name of :data:`~football_bench.physics.aero.AERO_MODELS`)."""

    def fly(
        self,
        pos0_m: np.ndarray,
        vel0_mps: np.ndarray,
        omega0_radps: np.ndarray,
        params: FlightParams,
        *,
        planes_y_m: np.ndarray | None = None,
        plane_stops: Sequence[bool] = (),
        record: bool = False,
    ) -> FlightResult:
        """Fly ``n`` kicks from ``pos0_m`` with take-off velocity and spin (world frame).

        Each flight ends on the ground (z = 0 descending), at the ceiling, on a stopping
        plane, or at the time cap. See :class:`Kicks` for the planes.
        """
        return self.fly_kicks(Kicks.make(pos0_m, vel0_mps, omega0_radps, params, planes_y_m, plane_stops), record)

    @abstractmethod
    def fly_kicks(self, kicks: Kicks, record: bool = False) -> FlightResult:
        """Fly already validated kicks."""


def sample_kick_mix(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The suite's reference kick mix (benchmarks and the uncertainty study), from the ground:
    speed uniform in 5-34 m/s, elevation uniform in 3-70 deg, azimuth uniform, spin magnitude
    uniform in 0-62.8 rad/s about a uniformly random axis. Mean flight about 1.35 s.

    Returns velocities [m/s] and spins [rad/s], each ``(n, 3)``.
    """
    speed = rng.uniform(5.0, C.MAX_SPEED_MPS, n)
    elevation = np.radians(rng.uniform(3.0, 70.0, n))
    azimuth = rng.uniform(0.0, 2.0 * np.pi, n)
    vel = speed[:, None] * np.column_stack(
        [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
    )
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return vel, axis * rng.uniform(0.0, C.MAX_SPIN_RADPS, (n, 1))
