"""The torch engine: the paper's model flown on batched tensors, on any device (CPU or CUDA).

The same force law (the formulas of :mod:`~football_bench.physics.aero`, evaluated on
tensors), the same RK4 step, the same step refinement (:mod:`~football_bench.physics.refine`)
and the same events (:mod:`~football_bench.physics.events`) as the fast engine, for a whole
batch at once: one loop over sub-steps in which every flight takes its own sub-step (whole,
or halved where its lift direction swings), masked, so that flights end independently.
Float64 by default; float32 on request.

Events are found in two stages, so that the loop stays cheap. In the loop, every level
(ground, ceiling, each plane) gets the bracket of ``events.first_crossing``: a crossing at
the start, a sign change over the step, or an extremum inside it that could reach the level
(the Bernstein hull of the cubic rules out almost all; the rest get the extremum's
bisection); a flight ends in the step where an ending level has one. After the loop, the
last step of every flight and the step of every reported crossing are located once,
batched, by the same bisection, and the earliest ending crossing wins in the order of
``events.scan_step`` (ground, ceiling, then the stopping planes).

Tensors hold one flight per column: states ``(9, n)`` (position [m], velocity [m/s], world
spin [rad/s]), packed parameters ``(N_PACKED, n)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from football_bench.physics import constants as C
from football_bench.physics.aero import (
    DEFAULT_AERO,
    GOFF2010,
    PAN2022,
    area_factor,
    drag_coefficient_speed_part_law,
    drag_gain,
    fitted_lift_coefficient,
    goff2010_drag_coefficient_law,
    kl2018_lift_coefficient_law,
    lift_gain,
)
from football_bench.physics.events import BISECTIONS, NO_CROSSING, Event, hermite, hermite_rate
from football_bench.physics.flight import DEFAULT_TIMESTEP_S, Engine, FlightResult, Kicks
from football_bench.physics.params import N_PACKED, P_DRAG, P_MASS, P_RADIUS, P_RHO
from football_bench.physics.refine import SWING_RAD, TICKS_PER_STEP

_G = C.GRAVITY_MPS2
_ETA = C.SPIN_DECAY_PER_S
_COS_SWING = math.cos(SWING_RAD)
_cd_speed_part = drag_coefficient_speed_part_law(torch.exp)
_kl2018_cl = kl2018_lift_coefficient_law(_cd_speed_part, fitted_lift_coefficient, torch.where)
_goff2010_cd = goff2010_drag_coefficient_law(torch.exp, torch.where)
_hermite, _hermite_rate = hermite.py_func, hermite_rate.py_func  # plain arithmetic: works on tensors
DTYPES: dict[str, torch.dtype] = {"float64": torch.float64, "float32": torch.float32}


def pack_params(air_density_kgpm3: Tensor, mass_kg: Tensor, radius_m: Tensor, ball_type: Tensor) -> Tensor:
    """The ``(n, N_PACKED)`` rows of :meth:`FlightParams.packed`, built from tensors on their device."""
    coeffs = torch.tensor(C.DRAG_COEFFS.tolist(), dtype=air_density_kgpm3.dtype, device=air_density_kgpm3.device)
    out = torch.empty((air_density_kgpm3.shape[0], N_PACKED), dtype=coeffs.dtype, device=coeffs.device)
    out[:, P_RHO], out[:, P_MASS], out[:, P_RADIUS] = air_density_kgpm3, mass_kg, radius_m
    out[:, P_DRAG:] = coeffs[ball_type.long()]
    return out


@dataclass(frozen=True)
class TensorParams:
    """:class:`FlightParams` as tensors on one device: one entry per flight."""

    air_density_kgpm3: Tensor
    mass_kg: Tensor
    radius_m: Tensor
    ball_type: Tensor

    def packed(self) -> Tensor:
        """The ``(n, N_PACKED)`` rows the torch engine reads (:func:`pack_params`)."""
        return pack_params(self.air_density_kgpm3, self.mass_kg, self.radius_m, self.ball_type)

    def as_dict(self) -> dict[str, Tensor]:
        return {
            "air_density_kgpm3": self.air_density_kgpm3,
            "mass_kg": self.mass_kg,
            "radius_m": self.radius_m,
            "ball_type": self.ball_type,
        }


def _norm(a: Tensor) -> Tensor:
    return torch.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def _dot(a: Tensor, b: Tensor) -> Tensor:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: Tensor, b: Tensor) -> Tensor:
    return torch.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _gains(k: Tensor, speed: Tensor, spin: Tensor, cross: Tensor, p: Tensor, aero: int) -> tuple[Tensor, Tensor]:
    """The drag and lift gains of :func:`~football_bench.physics.aero.aero_force_scalar` under model ``aero``
    (the lift gain only where ``|v| > 0`` and ``|w x v| > 0``)."""
    if aero == PAN2022:
        return drag_gain(k, speed, spin, _cd_speed_part(speed, p), p), lift_gain(k, speed, spin, cross, p)
    sp = p[P_RADIUS] * spin / speed
    if aero == GOFF2010:
        drag = -k * _goff2010_cd(speed, torch.where(speed > 0, sp, 0.0)) * speed
        cl = fitted_lift_coefficient(sp)
    else:
        drag = drag_gain(k, speed, spin, _cd_speed_part(speed, p), p)
        cl = _kl2018_cl(speed, sp, p)
    lift = k * speed * speed * cl / cross
    return drag, lift


def derivative(x: Tensor, p: Tensor, aero: int = PAN2022) -> Tensor:
    """d/dt of states ``x`` ``(9, n)`` under eqs. 21-26 and aerodynamic model ``aero`` (a code), for packed
    parameters ``p`` ``(N_PACKED, n)``."""
    v, w = x[3:6], x[6:9]
    speed, spin = _norm(v), _norm(w)
    c = _cross(w, v)
    cross = _norm(c)
    k = area_factor(p)
    drag, lift_gain_ = _gains(k, speed, spin, cross, p, aero)
    lift = torch.where((cross > 0) & (speed > 0), lift_gain_, 0.0)
    acc = (drag * v + lift * c) / p[P_MASS]
    acc[2] -= _G
    return torch.cat([v, acc, -_ETA * w])


def rk4_step(x: Tensor, p: Tensor, h_s: Tensor, aero: int = PAN2022) -> Tensor:
    """One classical RK4 step of per-flight length ``h_s`` ``(n,)`` [s] from states ``x`` ``(9, n)``."""
    k1 = derivative(x, p, aero)
    k2 = derivative(x + 0.5 * h_s * k1, p, aero)
    k3 = derivative(x + 0.5 * h_s * k2, p, aero)
    k4 = derivative(x + h_s * k3, p, aero)
    return x + h_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def swings(omega0: Tensor, vel_a: Tensor, vel_b: Tensor) -> Tensor:
    """:func:`refine.swings` per column: whether ``w0 x v`` turns by more than ``SWING_RAD`` from ``a`` to ``b``."""
    c1, c2 = _cross(omega0, vel_a), _cross(omega0, vel_b)
    n1, n2 = _dot(c1, c1), _dot(c2, c2)
    return torch.where((n1 == 0) | (n2 == 0), n1 != n2, _dot(c1, c2) < _COS_SWING * torch.sqrt(n1 * n2))


def trial_step(x: Tensor, p: Tensor, omega0: Tensor, h_s: Tensor, aero: int = PAN2022) -> tuple[Tensor, Tensor]:
    """A sub-step tried from ``x``: the RK4 state after it and whether its lift direction swings."""
    x1 = rk4_step(x, p, h_s, aero)
    return x1, swings(omega0, x[3:6], x1[3:6])


def _beyond(f: Tensor, rising: Tensor) -> Tensor:
    """Whether ``f`` is strictly on the side of the level that ``rising`` names."""
    return torch.where(rising, f > 0, f < 0)


def _heads(f: Tensor, direction: Tensor) -> Tensor:
    """Whether ``f``'s side of the level is the one ``direction`` (+1 up, -1 down, 0 either) asks for."""
    return (direction == 0) | ((f > 0) == (direction > 0))


def _rate_root(h: Tensor, a0: Tensor, da0: Tensor, a1: Tensor, da1: Tensor) -> Tensor:
    """``events._rate_root``: the step fraction where the interpolant's rate vanishes."""
    lo, hi = torch.zeros_like(a0), torch.ones_like(a0)
    rising = da0 > 0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        right = (_hermite_rate(mid, h, a0, da0, a1, da1) > 0) == rising
        lo, hi = torch.where(right, mid, lo), torch.where(right, hi, mid)
    return 0.5 * (lo + hi)


def bracket(h: Tensor, a0: Tensor, da0: Tensor, a1: Tensor, da1: Tensor, level: Tensor, direction: Tensor) -> Tensor:
    """Where the interpolant's first crossing of ``level`` lies in a step, as ``events.first_crossing`` decides.

    Returns ``s_hi``: 0 for a crossing at the start, 1 for a sign change over the step, the
    extremum's step fraction for a crossing and return inside it, ``NO_CROSSING`` for none;
    the crossing lies in ``[0, s_hi]``. All arguments broadcast; ``direction`` as there.
    An extremum is bisected only where the Bernstein control points of the cubic do not all
    lie strictly on the start's side (inside the hull, the curve cannot reach the level).
    """
    h, a0, da0, a1, da1, level, direction = torch.broadcast_tensors(h, a0, da0, a1, da1, level, direction)
    f0 = a0 - level
    f0 = torch.where(f0 == 0, h * da0, f0)  # from the level: search f(s) / s, whose value at 0 is the rate
    f1 = a1 - level
    rising = f0 > 0
    same = (f1 == 0) | ((f1 > 0) == rising)
    s_hi = torch.full_like(a0, NO_CROSSING)
    s_hi = torch.where((f0 == 0) & (f1 != 0) & _heads(f1, direction), 0.0, s_hi)
    s_hi = torch.where((f0 != 0) & ~same & _heads(f1, direction), 1.0, s_hi)
    third = h / 3.0
    hull_clear = _beyond(a0 - level + third * da0, rising) & _beyond(f1 - third * da1, rising) & _beyond(f1, rising)
    turning = (f0 != 0) & same & (da0 * da1 < 0) & ~hull_clear
    if turning.any():
        i = turning.nonzero(as_tuple=True)
        s_ext = _rate_root(h[i], a0[i], da0[i], a1[i], da1[i])
        f_ext = _hermite(s_ext, h[i], a0[i], da0[i], a1[i], da1[i]) - level[i]
        crosses = (f_ext != 0) & ((f_ext > 0) != rising[i]) & _heads(f_ext, direction[i])
        s_hi[i] = torch.where(crosses, s_ext, NO_CROSSING)
    return s_hi


def locate(h: Tensor, a0: Tensor, da0: Tensor, a1: Tensor, da1: Tensor, level: Tensor, s_hi: Tensor) -> Tensor:
    """The crossing's step fraction inside the bracket ``[0, s_hi]`` of :func:`bracket`, by the
    bisection of ``events.first_crossing`` (``NO_CROSSING`` where ``s_hi`` says none)."""
    h, a0, da0, a1, da1, level, s_hi = torch.broadcast_tensors(h, a0, da0, a1, da1, level, s_hi)
    f0 = a0 - level
    from_level = f0 == 0
    f_lo = torch.where(from_level, h * da0, f0)
    lo, hi = torch.zeros_like(a0), s_hi.clone()
    hit, s_hit = torch.zeros_like(from_level), torch.zeros_like(a0)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        f_mid = _hermite(mid, h, a0, da0, a1, da1) - level
        f_mid = torch.where(from_level, f_mid / mid, f_mid)
        newly = ~hit & (f_mid == 0)
        s_hit, hit = torch.where(newly, mid, s_hit), hit | newly
        right = (f_mid > 0) == (f_lo > 0)
        lo, f_lo, hi = torch.where(right, mid, lo), torch.where(right, f_mid, f_lo), torch.where(right, hi, mid)
    s = torch.where(hit, s_hit, 0.5 * (lo + hi))
    return torch.where(s_hi == 0, 0.0, torch.where(s_hi <= 1, s, NO_CROSSING))


def end_state(s: Tensor, h: Tensor, x0: Tensor, x1: Tensor) -> Tensor:
    """``events.end_state`` per column: the state ``(9, n)`` at step fraction ``s`` between ``x0`` and ``x1``."""
    pos = _hermite(s, h, x0[0:3], x0[3:6], x1[0:3], x1[3:6])
    vel = _hermite_rate(s, h, x0[0:3], x0[3:6], x1[0:3], x1[3:6])
    spin = _hermite(s, h, x0[6:9], -_ETA * x0[6:9], x1[6:9], -_ETA * x1[6:9])
    return torch.cat([pos, vel, spin])


@dataclass(frozen=True)
class TensorFlights:
    """:class:`FlightResult`'s fields as tensors on the engine's device, in the same shapes and units."""

    event: Tensor
    plane: Tensor
    t_f_s: Tensor
    end_state: Tensor
    cross_t_s: Tensor
    cross_pos_m: Tensor

    @property
    def end_pos_m(self) -> Tensor:
        """Ball centre at the end [m], ``(n, 3)``."""
        return self.end_state[:, 0:3]

    def numpy(self) -> FlightResult:
        """The flights as a :class:`FlightResult` (float64 numpy arrays, on the host)."""

        def host(t: Tensor) -> np.ndarray:
            return t.detach().cpu().numpy().astype(np.float64)

        return FlightResult(
            event=self.event.cpu().numpy().astype(np.int8),
            plane=self.plane.cpu().numpy().astype(np.int64),
            t_f_s=host(self.t_f_s),
            end_state=host(self.end_state),
            cross_t_s=host(self.cross_t_s),
            cross_pos_m=host(self.cross_pos_m),
        )


@dataclass(frozen=True)
class _Levels:
    """The levels a flight watches, as rows: ground, ceiling, then one per plane."""

    coord: Tensor  # (L,) state row of the watched coordinate: z, z, then y
    value: Tensor  # (L, n) the level [m]
    direction: Tensor  # (L, 1) +1 up, -1 down, 0 either way
    ending: Tensor  # (L,) whether crossing the row ends the flight
    reported: list[int]  # rows of the reported planes

    @classmethod
    def make(cls, planes_y_m: Tensor, stops: Sequence[bool], ceiling_m: float) -> _Levels:
        n, k = planes_y_m.shape
        dev = planes_y_m.device
        floor_ceiling = torch.tensor([[C.GROUND_Z_M], [ceiling_m]], dtype=planes_y_m.dtype, device=dev).expand(2, n)
        return cls(
            coord=torch.tensor([2, 2] + [1] * k, device=dev),
            value=torch.cat([floor_ceiling, planes_y_m.T]),
            direction=torch.tensor([[-1], [1]] + [[0]] * k, device=dev),
            ending=torch.tensor([True, True, *stops], device=dev),
            reported=[2 + j for j, stop in enumerate(stops) if not stop],
        )

    def rows(self, x0: Tensor, x1: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Position and rate of each row's coordinate at both ends of a step."""
        return x0[self.coord], x0[self.coord + 3], x1[self.coord], x1[self.coord + 3]


class TorchEngine(Engine):
    """The fast engine's model and event logic on batched torch tensors; for GPUs (and CPUs).

    ``device`` is any torch device (``"cpu"``, ``"cuda"``, ``"cuda:1"``); ``dtype`` is
    ``torch.float64`` (default) or ``torch.float32`` (or their names). ``compile=True`` fuses
    the RK4 sub-step (most of the work) with ``torch.compile``: far fewer kernel launches on a
    GPU, at a compile time of a minute or so per process.
    """

    name = "torch"

    def __init__(
        self,
        timestep_s: float = DEFAULT_TIMESTEP_S,
        ceiling_m: float = C.CEILING_Z_M,
        *,
        device: str | torch.device = "cpu",
        dtype: torch.dtype | str = torch.float64,
        compile: bool = False,
        aero: str = DEFAULT_AERO,
    ) -> None:
        super().__init__(timestep_s, ceiling_m, aero)
        self.device = torch.device(device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(f"device {str(device)!r} asked for, but torch.cuda.is_available() is False here.")
        resolved = DTYPES.get(dtype) if isinstance(dtype, str) else dtype
        if resolved not in DTYPES.values():
            raise ValueError(f"dtype={dtype!r}: the torch engine computes in float64 or float32.")
        self.dtype: torch.dtype = resolved
        self.compiled = compile
        self._trial_step = torch.compile(trial_step, dynamic=True) if compile else trial_step

    def fly_kicks(self, kicks: Kicks, record: bool = False) -> FlightResult:
        flights, tracks = self._fly(
            self._columns(kicks.pos0_m, kicks.vel0_mps, kicks.omega0_radps),
            self._columns(kicks.params.packed()),
            self._tensor(kicks.planes_y_m),
            [bool(s) for s in kicks.plane_stops],
            record,
        )
        result = flights.numpy()
        if tracks is None:
            return result
        samples, lengths = tracks
        host = samples.cpu().numpy().astype(np.float64)
        return result.with_trajectories([host[i, :length].copy() for i, length in enumerate(lengths.tolist())])

    def sample_params(self, generator: torch.Generator, n: int) -> TensorParams:
        """``n`` flights' parameters drawn on the engine's device from ``generator`` (on that device), uniformly
        from Table 3 and Table 2 as :meth:`FlightParams.sample` draws them, but from torch's stream: the
        same seed on the same device gives the same draws, not numpy's."""
        if generator.device.type != self.device.type:
            raise ValueError(f"the generator is on {generator.device}, the engine on {self.device}; use one device.")

        def uniform(bounds: tuple[float, float]) -> Tensor:
            u = torch.rand(n, generator=generator, dtype=self.dtype, device=self.device)
            return bounds[0] + (bounds[1] - bounds[0]) * u

        return TensorParams(
            uniform(C.AIR_DENSITY_RANGE_KGPM3),
            uniform(C.MASS_RANGE_KG),
            uniform(C.RADIUS_RANGE_M),
            torch.randint(0, len(C.BALL_NAMES), (n,), generator=generator, device=self.device),
        )

    def fly_tensors(
        self,
        pos0_m: Tensor,
        vel0_mps: Tensor,
        omega0_radps: Tensor,
        params: Tensor,
        planes_y_m: Tensor | None = None,
        plane_stops: Sequence[bool] = (),
    ) -> TensorFlights:
        """:meth:`fly` on tensors, kept on the engine's device: ``(n, 3)`` take-off states, packed
        parameters ``(n, N_PACKED)`` (see :func:`pack_params`) and planes ``(n, k)`` (or ``(k,)``)."""
        pos = self._vectors("pos0_m", pos0_m, None, 3)
        n = pos.shape[0]
        vel, omega = self._vectors("vel0_mps", vel0_mps, n, 3), self._vectors("omega0_radps", omega0_radps, n, 3)
        packed = self._vectors("params", params, n, N_PACKED)
        if bool(((packed[:, P_RHO] < 0) | (packed[:, P_MASS] <= 0) | (packed[:, P_RADIUS] <= 0)).any()):
            raise ValueError("params need air density >= 0 and mass and radius > 0 in every row.")
        stops = [bool(s) for s in plane_stops]
        planes = self._tensor(torch.zeros((n, len(stops))) if planes_y_m is None else planes_y_m)
        if planes.ndim == 1:
            planes = planes.expand(n, planes.shape[0])
        if planes.shape != (n, len(stops)):
            raise ValueError(
                f"planes_y_m has shape {tuple(planes.shape)}; expected ({n}, {len(stops)}): "
                "one y per flight for each entry of plane_stops."
            )
        if not bool(torch.isfinite(planes).all()):
            raise ValueError("planes_y_m contains NaN or inf; every plane needs a finite y.")
        return self._fly(self._columns(pos, vel, omega), self._columns(packed), planes, stops, record=False)[0]

    def _tensor(self, value: Tensor | np.ndarray) -> Tensor:
        """``value`` in the engine's dtype on its device (numpy arrays copied, read-only ones too)."""
        if isinstance(value, Tensor):
            return value.to(device=self.device, dtype=self.dtype)
        return torch.tensor(np.asarray(value), dtype=self.dtype, device=self.device)

    def _columns(self, *rows: Tensor | np.ndarray) -> Tensor:
        """Row-per-flight arrays side by side, as one contiguous tensor of columns (one per flight)."""
        return torch.cat([self._tensor(r) for r in rows], dim=1).T.contiguous()

    def _vectors(self, name: str, value: Tensor, n: int | None, width: int) -> Tensor:
        """``value`` on the engine's device and dtype, shape ``(n, width)`` and finite, or a ``ValueError``."""
        t = self._tensor(value)
        if t.ndim != 2 or t.shape[1] != width or (n is not None and t.shape[0] != n):
            raise ValueError(f"{name} has shape {tuple(t.shape)}; expected ({'n' if n is None else n}, {width}).")
        bad = ~torch.isfinite(t)
        if bool(bad.any()):
            row, col = bad.nonzero()[0].tolist()
            raise ValueError(f"{name}[{row}, {col}] is {t[row, col].item()}; every entry must be finite.")
        return t

    def _fly(
        self, state0: Tensor, packed: Tensor, planes_y_m: Tensor, stops: list[bool], record: bool
    ) -> tuple[TensorFlights, tuple[Tensor, Tensor] | None]:
        """Fly states ``(9, n)`` with parameters ``(N_PACKED, n)``; with ``record``, also the trajectories
        as ``(samples, lengths)``."""
        n, dev, dt, h = state0.shape[1], self.device, self.dtype, self.timestep_s
        levels = _Levels.make(planes_y_m, stops, self.ceiling_m)
        n_rep = len(levels.reported)
        # What the loop hands to the final pass, per flight: its last step (t0, h, x0, x1), where
        # it ended, and per reported plane the step (t0, h, x0[:6], x1[:6]) of its first crossing.
        last = torch.zeros((20, n), dtype=dt, device=dev)
        last_step = torch.zeros(n, dtype=torch.int64, device=dev)
        timed_out = torch.zeros(n, dtype=torch.bool, device=dev)
        rep_steps = torch.full((n_rep, n, 14), math.nan, dtype=dt, device=dev)
        tracks = torch.zeros((n, self.max_steps + 2, 4), dtype=dt, device=dev) if record else None
        if tracks is not None:
            tracks[:, 0, 1:] = state0[0:3].T

        # The flights still in the air (compacted as they land): their columns and stepping state.
        idx = torch.arange(n, device=dev)
        x, p, level = state0, packed, levels.value
        omega0 = state0[6:9]
        step, done = torch.zeros(n, dtype=torch.int64, device=dev), torch.zeros(n, dtype=torch.int64, device=dev)
        ticks = torch.full((n,), TICKS_PER_STEP, dtype=torch.int64, device=dev)
        crossed = torch.zeros((n_rep, n), dtype=torch.bool, device=dev)
        alive = torch.ones(n, dtype=torch.bool, device=dev)
        n_alive = n
        while n_alive > 0:
            tk = torch.minimum(ticks, TICKS_PER_STEP - done)
            h_s = h * tk.to(dt) / TICKS_PER_STEP
            t0 = step.to(dt) * h + h * done.to(dt) / TICKS_PER_STEP
            x1, swing = self._trial_step(x, p, omega0, h_s, self.aero_code)
            reject = alive & (tk > 1) & swing
            accept = alive & ~reject
            hits = (bracket(h_s, *levels.rows(x, x1), level, levels.direction) <= 1) & accept
            ends = (hits & levels.ending[:, None]).any(dim=0)
            new_rep = hits[levels.reported] & ~ends & ~crossed
            crossed |= new_rep
            if n_rep:
                j, col = new_rep.nonzero(as_tuple=True)
                rep_steps[j, idx[col]] = torch.cat([t0[None, col], h_s[None, col], x[0:6, col], x1[0:6, col]]).T
            go_on = accept & ~ends
            done = torch.where(go_on, done + tk, done)
            ticks = torch.where(reject, tk // 2, torch.where(go_on, tk * 2, ticks))
            completed = go_on & (done == TICKS_PER_STEP)
            step = step + completed.long()
            done = torch.where(completed, 0, done)
            ticks = torch.where(completed, TICKS_PER_STEP, ticks)
            out = completed & (step == self.max_steps)
            finished = (ends | out).nonzero().squeeze(1)
            cols = idx[finished]
            last[:, cols] = torch.cat([t0[None, finished], h_s[None, finished], x[:, finished], x1[:, finished]])
            last_step[cols], timed_out[cols] = step[finished], out[finished]
            x = torch.where(go_on, x1, x)
            if tracks is not None:
                c = completed.nonzero().squeeze(1)
                tracks[idx[c], step[c]] = torch.cat([step[None, c].to(dt) * h, x[0:3, c]]).T
            alive &= ~(ends | out)
            n_alive -= finished.numel()
            if 0 < n_alive <= alive.shape[0] // 2:
                keep = alive.nonzero().squeeze(1)
                idx, x, p, level, omega0 = idx[keep], x[:, keep], p[:, keep], level[:, keep], omega0[:, keep]
                step, done, ticks, crossed, alive = step[keep], done[keep], ticks[keep], crossed[:, keep], alive[keep]

        flights = self._finish(levels, last, timed_out, rep_steps)
        if tracks is None:
            return flights, None
        ended = ~timed_out
        rows = torch.arange(n, device=dev)[ended]
        tracks[rows, last_step[ended] + 1] = torch.cat([flights.t_f_s[ended, None], flights.end_state[ended, 0:3]], 1)
        lengths = torch.where(timed_out, self.max_steps + 1, last_step + 2)
        return flights, (tracks, lengths)

    def _finish(self, levels: _Levels, last: Tensor, timed_out: Tensor, rep_steps: Tensor) -> TensorFlights:
        """Locate every flight's end in its last step and its reported crossings in theirs."""
        t0, h_s, x0, x1 = last[0], last[1], last[2:11], last[11:20]
        n, n_planes = x0.shape[1], levels.value.shape[0] - 2
        dev, dt = x0.device, x0.dtype
        rows = levels.rows(x0, x1)
        s = locate(h_s, *rows, levels.value, bracket(h_s, *rows, levels.value, levels.direction))
        s_end, first = torch.where(levels.ending[:, None], s, NO_CROSSING).min(dim=0)
        event = torch.where(
            first == 0, int(Event.GROUND), torch.where(first == 1, int(Event.CEILING), int(Event.PLANE))
        )
        event = torch.where(timed_out, int(Event.TIMEOUT), event).to(torch.int8)
        plane = torch.where(timed_out | (first < 2), -1, first - 2)
        t_f = torch.where(timed_out, self.max_steps * self.timestep_s, t0 + s_end * h_s)
        end = torch.where(timed_out, x1, end_state(s_end, h_s, x0, x1))

        cross_t = torch.full((n, n_planes), math.nan, dtype=dt, device=dev)
        cross_pos = torch.full((n, n_planes, 3), math.nan, dtype=dt, device=dev)
        if levels.reported:
            # First crossings inside the last step count if no later than the end.
            rep = torch.tensor(levels.reported, device=dev)
            s_rep = s[rep]
            here = torch.isnan(rep_steps[..., 0]) & ~timed_out & (s_rep <= s_end) & (s_rep != NO_CROSSING)
            pos = _hermite(s_rep, h_s, x0[0:3, None], x0[3:6, None], x1[0:3, None], x1[3:6, None])
            cross_t[:, rep - 2] = torch.where(here, t0 + s_rep * h_s, math.nan).T
            cross_pos[:, rep - 2] = torch.where(here, pos, math.nan).permute(2, 1, 0)
            # Earlier first crossings: in the step the loop kept.
            j, col = (~torch.isnan(rep_steps[..., 0])).nonzero(as_tuple=True)
            st = rep_steps[j, col].T
            y_rows = (st[3], st[6], st[9], st[12])
            y_level = levels.value[rep[j], col]
            either_way = levels.direction.new_zeros(())
            s_st = locate(st[1], *y_rows, y_level, bracket(st[1], *y_rows, y_level, either_way))
            cross_t[col, rep[j] - 2] = st[0] + s_st * st[1]
            cross_pos[col, rep[j] - 2] = _hermite(s_st, st[1], st[2:5], st[5:8], st[8:11], st[11:14]).T
        return TensorFlights(event, plane, t_f, end.T, cross_t, cross_pos)
