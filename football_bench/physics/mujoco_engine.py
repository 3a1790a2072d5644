"""The MuJoCo engine: many balls flown at once in one MuJoCo model of a scene.

MuJoCo integrates with its RK4 and gravity; the paper's aerodynamics enters through the
passive-force callback, which MuJoCo evaluates at every RK4 stage (``xfrc_applied`` would
be held constant over the four stages). Known pitfalls, handled here:

- a free joint's angular velocity in ``qvel`` is in the body frame: the callback rotates it
  into the world frame for the Magnus force, and applies the spin-decay torque
  ``-eta I w`` in the body frame, where ``I = 2/3 m r^2`` (the thin shell, set explicitly);
- ``mjcb_passive`` is one process-wide global: the engine installs a trampoline only while
  it flies, serves its own model, hands any other model to the callback it found, and
  restores that callback afterwards;
- masses and inertias written into a compiled model take effect only after
  ``mj_setConst``, which the engine calls for every batch (its cost grows with the square
  of the number of balls, hence batches of ``batch_size``).

Kicks are flown in batches sorted by their vacuum flight time, so that balls of one batch
land at about the same time and few steps are spent on balls already down.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco
import numba as nb
import numpy as np

from football_bench import constants as K
from football_bench.physics import constants as C
from football_bench.physics.aero import DEFAULT_AERO, aero_force_scalar
from football_bench.physics.events import NO_EVENT, Event, end_state, scan_step
from football_bench.physics.flight import DEFAULT_TIMESTEP_S, Engine, FlightResult, Kicks, empty_result
from football_bench.physics.params import P_MASS, P_RADIUS, FlightParams
from football_bench.physics.refine import TICKS_PER_STEP, swings


@nb.njit(cache=True)
def _apply_aero(
    qvel: np.ndarray,
    xmat: np.ndarray,
    qfrc: np.ndarray,
    dofadr: np.ndarray,
    body: np.ndarray,
    packed: np.ndarray,
    inertia: np.ndarray,
    eta: float,
    aero: int,
) -> None:
    """Add the aerodynamic force (world frame) and spin-decay torque (body frame) to ``qfrc``."""
    for i in range(dofadr.shape[0]):
        a, b = dofadr[i], body[i]
        wbx, wby, wbz = qvel[a + 3], qvel[a + 4], qvel[a + 5]
        r = xmat[b]
        wx = r[0] * wbx + r[1] * wby + r[2] * wbz
        wy = r[3] * wbx + r[4] * wby + r[5] * wbz
        wz = r[6] * wbx + r[7] * wby + r[8] * wbz
        fx, fy, fz = aero_force_scalar(qvel[a], qvel[a + 1], qvel[a + 2], wx, wy, wz, packed[i], aero)
        qfrc[a] += fx
        qfrc[a + 1] += fy
        qfrc[a + 2] += fz
        qfrc[a + 3] -= eta * inertia[i] * wbx
        qfrc[a + 4] -= eta * inertia[i] * wby
        qfrc[a + 5] -= eta * inertia[i] * wbz


@nb.njit(cache=True)
def _scan_batch(
    t0: float,
    h: float,
    prev: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qposadr: np.ndarray,
    dofadr: np.ndarray,
    ceiling: float,
    planes: np.ndarray,
    stops: np.ndarray,
    done: np.ndarray,
    event: np.ndarray,
    plane: np.ndarray,
    t_f: np.ndarray,
    end_x: np.ndarray,
    cross_t: np.ndarray,
    cross_p: np.ndarray,
) -> None:
    """Event scan of one step for every ball still flying; ``prev`` (position, velocity,
    world spin) advances to the new state."""
    x1 = np.empty(9)
    for i in range(done.shape[0]):
        if done[i]:
            continue
        q, a = qposadr[i], dofadr[i]
        for j in range(3):
            x1[j] = qpos[q + j]
            x1[3 + j] = qvel[a + j]
        _rotate(qpos[q + 3 : q + 7], qvel[a + 3 : a + 6], x1[6:9])
        x0 = prev[i]
        ev, pl, s = scan_step(
            t0, h, x0[0:3], x0[3:6], x1[0:3], x1[3:6], ceiling, planes[i], stops, cross_t[i], cross_p[i]
        )
        if ev != NO_EVENT:
            end_state(s, h, x0, x1, C.SPIN_DECAY_PER_S, end_x[i])
            event[i], plane[i], t_f[i], done[i] = ev, pl, t0 + s * h, True
        x0[:] = x1


@nb.njit(cache=True, inline="always")
def _rotate(quat: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """``out = R(quat) v`` for a unit quaternion ``(w, x, y, z)``: body frame to world frame."""
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    tx = 2.0 * (y * v[2] - z * v[1])
    ty = 2.0 * (z * v[0] - x * v[2])
    tz = 2.0 * (x * v[1] - y * v[0])
    out[0] = v[0] + w * tx + (y * tz - z * ty)
    out[1] = v[1] + w * ty + (z * tx - x * tz)
    out[2] = v[2] + w * tz + (x * ty - y * tx)


@nb.njit(cache=True)
def _any_swing(omega0: np.ndarray, prev: np.ndarray, qvel: np.ndarray, dofadr: np.ndarray, done: np.ndarray) -> bool:
    """Whether any flying ball's lift direction swung too far in the last step (see ``refine``)."""
    for i in range(done.shape[0]):
        a = dofadr[i]
        if not done[i] and swings(
            omega0[i, 0],
            omega0[i, 1],
            omega0[i, 2],
            prev[i, 3],
            prev[i, 4],
            prev[i, 5],
            qvel[a],
            qvel[a + 1],
            qvel[a + 2],
        ):
            return True
    return False


@contextmanager
def _passive_hook(model: mujoco.MjModel, hook: Callable[[mujoco.MjModel, mujoco.MjData], None]) -> Iterator[None]:
    """Route MuJoCo's process-wide passive callback to ``hook`` for ``model`` only, for a while."""
    previous = mujoco.get_mjcb_passive()
    address = model._address

    def trampoline(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m._address == address:
            hook(m, d)
        elif previous is not None:
            previous(m, d)

    mujoco.set_mjcb_passive(trampoline)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(previous)


def build_flight_model(scene_xml: Path, n_balls: int, timestep_s: float) -> mujoco.MjModel:
    """``scene_xml`` with its ball replaced by ``n_balls`` copies of ``ball.xml`` (prefixed ``ball<i>/``).

    Contacts and constraints are off: events are evaluated on the ball centre.
    """
    spec = mujoco.MjSpec.from_file(str(scene_xml))
    own_ball = spec.body(K.BALL_BODY)
    if own_ball is not None:
        spec.delete(own_ball)
    part = mujoco.MjSpec.from_file(str(K.BALL_XML))
    for i in range(n_balls):
        spec.worldbody.add_frame().attach_body(part.copy().body(K.BALL_PART_BODY), f"ball{i}/", "")
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, -C.GRAVITY_MPS2]
    spec.option.density = 0.0
    spec.option.viscosity = 0.0
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return spec.compile()


class MujocoEngine(Engine):
    """Flies kicks in a MuJoCo model of ``scene_xml``, ``batch_size`` balls at a time."""

    name = "mujoco"
    in_scene = True

    def __init__(
        self,
        timestep_s: float = DEFAULT_TIMESTEP_S,
        ceiling_m: float = C.CEILING_Z_M,
        *,
        scene_xml: Path = K.SCENE_FLIGHT_XML,
        batch_size: int = 128,
        aero: str = DEFAULT_AERO,
    ) -> None:
        super().__init__(timestep_s, ceiling_m, aero)
        if batch_size < 1:
            raise ValueError(f"batch_size={batch_size} must be >= 1.")
        self.batch_size = batch_size
        self.model = build_flight_model(Path(scene_xml), batch_size, self.timestep_s)
        self.data = mujoco.MjData(self.model)
        names = [f"ball{i}/{K.BALL_PART_BODY}" for i in range(batch_size)]
        self._body = np.array([self.model.body(nm).id for nm in names], dtype=np.int64)
        self._geom = np.array([self.model.body_geomadr[b] for b in self._body], dtype=np.int64)
        joints = np.array([self.model.body_jntadr[b] for b in self._body], dtype=np.int64)
        self._qposadr = self.model.jnt_qposadr[joints].astype(np.int64)
        self._dofadr = self.model.jnt_dofadr[joints].astype(np.int64)
        self._packed = FlightParams.nominal(batch_size).packed()
        self._inertia = np.zeros(batch_size)

    def _passive(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        _apply_aero(
            data.qvel,
            data.xmat,
            data.qfrc_passive,
            self._dofadr,
            self._body,
            self._packed,
            self._inertia,
            C.SPIN_DECAY_PER_S,
            self.aero_code,
        )

    def _advance(
        self,
        step: int,
        prev: np.ndarray,
        omega0: np.ndarray,
        kicks_planes: np.ndarray,
        stops: np.ndarray,
        done: np.ndarray,
        ended: np.ndarray,
        *outputs: np.ndarray,
    ) -> None:
        """One base step of every ball, in sub-steps where a lift direction swings (see ``refine``)."""
        m, d, h = self.model, self.data, self.timestep_s
        done_ticks, ticks = 0, TICKS_PER_STEP
        while done_ticks < TICKS_PER_STEP:
            ticks = min(ticks, TICKS_PER_STEP - done_ticks)
            qpos, qvel, time = d.qpos.copy(), d.qvel.copy(), d.time
            m.opt.timestep = h * ticks / TICKS_PER_STEP
            mujoco.mj_step(m, d)
            if ticks > 1 and _any_swing(omega0, prev, d.qvel, self._dofadr, done):
                d.qpos[:], d.qvel[:], d.time = qpos, qvel, time
                ticks //= 2
                continue
            flying = ~done
            _scan_batch(
                step * h + h * done_ticks / TICKS_PER_STEP,
                m.opt.timestep,
                prev,
                d.qpos,
                d.qvel,
                self._qposadr,
                self._dofadr,
                self.ceiling_m,
                kicks_planes,
                stops,
                done,
                *outputs,
            )
            ended[flying & done] = step
            done_ticks += ticks
            ticks *= 2
        m.opt.timestep = h

    def fly_kicks(self, kicks: Kicks, record: bool = False) -> FlightResult:
        n = len(kicks)
        out = empty_result(n, kicks.plane_stops.size)
        tracks: list[np.ndarray] | None = [np.empty((0, 4))] * n if record else None
        vacuum_time = 2.0 * np.maximum(kicks.vel0_mps[:, 2] + kicks.pos0_m[:, 2], 0.0) / C.GRAVITY_MPS2
        order = np.argsort(-vacuum_time, kind="stable")
        with _passive_hook(self.model, self._passive):
            for start in range(0, n, self.batch_size):
                self._fly_batch(kicks, order[start : start + self.batch_size], out, tracks)
        return out if tracks is None else out.with_trajectories(tracks)

    def _fly_batch(self, kicks: Kicks, idx: np.ndarray, out: FlightResult, tracks: list[np.ndarray] | None) -> None:
        m, d, k, n_slots, h = self.model, self.data, idx.size, self.batch_size, self.timestep_s
        packed = FlightParams.nominal(n_slots, air_density_kgpm3=0.0).packed()
        packed[:k] = kicks.params[idx].packed()
        self._packed[:] = packed
        self._inertia[:] = C.SHELL_INERTIA_FACTOR * packed[:, P_MASS] * packed[:, P_RADIUS] ** 2
        m.body_mass[self._body] = packed[:, P_MASS]
        m.body_inertia[self._body] = self._inertia[:, None]
        m.geom_size[self._geom, 0] = packed[:, P_RADIUS]
        mujoco.mj_setConst(m, d)
        mujoco.mj_resetData(m, d)
        # State rows: position, velocity, world spin; spare slots sit still in a vacuum, marked done.
        state = np.zeros((n_slots, 9))
        state[:k] = np.concatenate([kicks.pos0_m[idx], kicks.vel0_mps[idx], kicks.omega0_radps[idx]], axis=1)
        for j in range(3):
            d.qpos[self._qposadr + j] = state[:, j]
            d.qvel[self._dofadr + j] = state[:, 3 + j]
            # The orientation starts at identity, so the body-frame spin equals the world-frame one.
            d.qvel[self._dofadr + 3 + j] = state[:, 6 + j]
        d.qpos[self._qposadr + 3] = 1.0
        planes = np.zeros((n_slots, kicks.plane_stops.size))
        planes[:k] = kicks.planes_y_m[idx]
        done = np.arange(n_slots) >= k
        ev, pl, tf = np.full(n_slots, -1, np.int8), np.full(n_slots, -1, np.int64), np.zeros(n_slots)
        end_x = np.zeros((n_slots, 9))
        cross_t = np.full((n_slots, planes.shape[1]), np.nan)
        cross_p = np.full((n_slots, planes.shape[1], 3), np.nan)
        omega0, prev = state[:, 6:9].copy(), state
        positions = [prev[:k, 0:3].copy()] if tracks is not None else []
        ended = np.full(n_slots, self.max_steps)
        for step in range(self.max_steps):
            self._advance(
                step, prev, omega0, planes, kicks.plane_stops, done, ended, ev, pl, tf, end_x, cross_t, cross_p
            )
            if tracks is not None:
                positions.append(prev[:k, 0:3].copy())
            if done.all():
                break
        else:
            late = ~done
            ev[late], tf[late], end_x[late] = Event.TIMEOUT, self.max_steps * h, prev[late]
        out.event[idx], out.plane[idx], out.t_f_s[idx], out.end_state[idx] = ev[:k], pl[:k], tf[:k], end_x[:k]
        out.cross_t_s[idx], out.cross_pos_m[idx] = cross_t[:k], cross_p[:k]
        if tracks is not None:
            path = np.stack(positions, axis=1)
            for slot, i in enumerate(idx):
                steps = int(ended[slot]) + 1
                head = np.column_stack([np.arange(steps) * h, path[slot, :steps]])
                tracks[i] = np.vstack([head, [[tf[slot], *end_x[slot, 0:3]]]])
