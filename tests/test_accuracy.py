"""Both engines against an independent DOP853 integration (rtol = atol = 1e-10) of the same
equations: landing points within 1 cm over the whole action space, and within 1 cm of each other."""

from __future__ import annotations

import numpy as np
import pytest

from football_bench.physics import Event, FlightParams
from tests.conftest import action_space_kicks
from tests.reference import reference_flights

TOLERANCE_M = 0.01
N_KICKS = 1000


def special_kicks() -> tuple[np.ndarray, np.ndarray]:
    """Corners of the action space: at rest, straight up at full speed, flat at full speed
    with full backspin (Magnus lift beats gravity), spin parallel to the velocity, full topspin."""
    vel = np.array([[0, 0, 0], [0, 0, 34], [34, 0, 0], [20, 10, 15], [0, 30, 16]], dtype=float)
    spin = np.array([[0, 0, 62.8], [62.8, 0, 0], [0, -62.8, 0], [40, 20, 30], [62.8, 0, 0]], dtype=float)
    return vel, spin


@pytest.fixture(scope="module")
def kicks_and_reference():
    rng = np.random.default_rng(20261213)
    vel, spin = action_space_kicks(rng, N_KICKS)
    extra_vel, extra_spin = special_kicks()
    vel, spin = np.vstack([vel, extra_vel]), np.vstack([spin, extra_spin])
    n = vel.shape[0]
    pos = np.zeros((n, 3))
    params = FlightParams.sample(rng, n)
    ref = reference_flights(pos, vel, spin, params)
    return pos, vel, spin, params, ref


@pytest.fixture(scope="module")
def flights(kicks_and_reference, fast_engine, mujoco_engine):
    pos, vel, spin, params, _ = kicks_and_reference
    return {e.name: e.fly(pos, vel, spin, params) for e in (fast_engine, mujoco_engine)}


@pytest.mark.parametrize("name", ["fast", "mujoco"])
def test_landing_within_1cm_of_reference(kicks_and_reference, flights, name):
    *_, ref = kicks_and_reference
    result = flights[name]
    names = {Event.GROUND: "ground", Event.CEILING: "ceiling"}
    assert [names[Event(e)] for e in result.event] == [r[0] for r in ref]
    ref_end = np.array([r[2] for r in ref])
    error = np.linalg.norm(result.end_pos_m - ref_end, axis=1)
    assert error.max() < TOLERANCE_M, f"worst kick {error.argmax()}: {error.max():.4g} m"
    np.testing.assert_allclose(result.t_f_s, [r[1] for r in ref], atol=1e-3)


def test_engines_agree_within_1cm(flights):
    gap = np.linalg.norm(flights["fast"].end_pos_m - flights["mujoco"].end_pos_m, axis=1)
    assert gap.max() < TOLERANCE_M
    np.testing.assert_array_equal(flights["fast"].event, flights["mujoco"].event)


@pytest.mark.parametrize("name", ["fast", "mujoco"])
def test_plane_crossings_within_1cm_of_reference(name, fast_engine, mujoco_engine):
    engine = fast_engine if name == "fast" else mujoco_engine
    rng = np.random.default_rng(7)
    n = 150
    vel, spin = action_space_kicks(rng, n)
    vel[:, 1] = np.abs(vel[:, 1])  # towards the planes
    pos = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-25, -15, n), np.zeros(n)])
    planes = np.column_stack([pos[:, 1] + rng.uniform(9.15, 11.0, n), np.zeros(n)])
    params = FlightParams.sample(rng, n)
    result = engine.fly(pos, vel, spin, params, planes_y_m=planes, plane_stops=[True, True])
    for i, (event, _, end) in enumerate(reference_flights(pos, vel, spin, params, planes)):
        got = f"plane{result.plane[i]}" if result.event[i] == Event.PLANE else Event(result.event[i]).name.lower()
        assert got == event, i
        assert np.linalg.norm(result.end_pos_m[i] - end) < TOLERANCE_M
