"""The ball model and both engines: hand-computed coefficients, limiting cases, the
direction of every effect, determinism and bad input."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from football_bench import constants as K
from football_bench.physics import (
    Event,
    FlightParams,
    MujocoEngine,
    aero_force,
    drag_coefficient,
    lift_coefficient,
    make_engine,
)
from football_bench.physics import constants as C
from football_bench.tasks import TASKS, get_task
from tests.conftest import kick

ORIGIN = np.zeros((1, 3))
NO_SPIN = np.zeros((1, 3))


def hand_cd(a_c, v_c, v_s, b_min, b_max, v_min, v_max, b_r, v, sp):
    """Eq. 30 written out once more, term by term."""
    crisis = (a_c - b_min) / (1 + math.exp((v - v_c) / v_s))
    rise = (v - v_min) / (1 + math.exp(-(v - v_min) / v_s)) * (b_max - b_min) / (v_max - v_min)
    return crisis + b_min + rise + b_r * sp


def test_drag_coefficient_at_the_crisis_speed_by_hand():
    # Tango12 at v = v_c = 12.86 m/s, Sp = 0: the logistic term is exactly half its height:
    # (0.5452 - 0.1657) / 2 + 0.1657 + (12.86 - 16.22) / (1 + e^(3.36 / 1.304)) * 0.0296 / 18.78
    expected = 0.18975 + 0.1657 + (-3.36) / (1 + math.exp(3.36 / 1.304)) * 0.0296 / 18.78
    assert drag_coefficient(12.86, 0.0, 0) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(0.35508, abs=1e-5)


@pytest.mark.parametrize("ball", range(3))
@pytest.mark.parametrize("speed", [0.0, 5.0, 10.0, 12.5, 13.0, 15.0, 20.0, 34.0])
@pytest.mark.parametrize("sp", [0.0, 0.05, 0.3])
def test_drag_coefficient_matches_eq30(ball, speed, sp):
    assert drag_coefficient(speed, sp, ball) == pytest.approx(hand_cd(*C.DRAG_COEFFS[ball], speed, sp), rel=1e-12)


@pytest.mark.parametrize("ball", range(3))
def test_drag_crisis_between_12_and_13_mps(ball):
    speeds = np.linspace(5, 30, 2501)
    cd = drag_coefficient(speeds, 0.0, ball)
    steepest = speeds[np.argmin(np.gradient(cd, speeds))]
    assert 12.0 <= steepest <= 13.5
    assert drag_coefficient(8.0, 0.0, ball) > 0.44 and drag_coefficient(17.0, 0.0, ball) < 0.2


def test_lift_coefficient_by_hand():
    # (1 - 2.5e-4 * 20^2) * 0.2^0.83 = 0.9 * 0.26294...
    assert lift_coefficient(20.0, 0.2) == pytest.approx(0.9 * 0.2**0.83, rel=1e-12)
    assert lift_coefficient(20.0, 0.0) == 0.0


def test_aero_force_by_hand():
    params = FlightParams(np.array([1.2]), np.array([0.43]), np.array([0.11]), np.array([2]))
    v, w = np.array([[20.0, 0.0, 0.0]]), np.array([[0.0, -30.0, 0.0]])  # backspin on a ball moving +x
    k = 0.5 * 1.2 * math.pi * 0.11**2
    sp = 0.11 * 30 / 20
    drag = -k * hand_cd(*C.DRAG_COEFFS[2], 20.0, sp) * 20.0 * 20.0
    lift = k * (1 - 2.5e-4 * 400) * sp**0.83 * 400  # w x v = (0, 0, 600): straight up
    np.testing.assert_allclose(aero_force(v, w, params), [[drag, 0.0, lift]], rtol=1e-12)


def test_aero_force_is_finite_and_zero_at_rest():
    params = FlightParams.nominal(2)
    f = aero_force(np.zeros((2, 3)), np.array([[0, 0, 50.0], [10, 0, 0]]), params)
    np.testing.assert_array_equal(f, 0.0)


def test_vacuum_flight_is_the_parabola(engine):
    vel = np.array([[12.0, -7.0, 15.0], [3.0, 25.0, 9.0]])
    spin = np.array([[0.0, 40.0, 10.0], [-30.0, 0.0, 5.0]])
    r = engine.fly(np.zeros((2, 3)), vel, spin, FlightParams.nominal(2, air_density_kgpm3=0.0))
    t_f = 2 * vel[:, 2] / C.GRAVITY_MPS2
    np.testing.assert_allclose(r.t_f_s, t_f, rtol=1e-12)
    np.testing.assert_allclose(r.end_pos_m[:, :2], vel[:, :2] * t_f[:, None], rtol=1e-11)
    np.testing.assert_allclose(r.end_vel_mps, vel * [1, 1, -1], rtol=1e-11)
    assert np.all(r.event == Event.GROUND)


def carry(engine, vel, spin, params=None) -> tuple[float, np.ndarray, float]:
    """(range on the ground, landing point, peak height) of one kick."""
    r = engine.fly(ORIGIN, vel, spin, params or FlightParams.nominal(1), record=True)
    assert r.event[0] == Event.GROUND
    return float(np.linalg.norm(r.end_pos_m[0, :2])), r.end_pos_m[0], float(r.trajectories[0][:, 3].max())


def test_backspin_flies_higher_and_longer_topspin_shorter(engine):
    vel = kick(25.0, 20.0, azimuth_deg=0.0)  # along +x
    back, top = np.array([[0.0, -40.0, 0.0]]), np.array([[0.0, 40.0, 0.0]])
    d0, _, h0 = carry(engine, vel, NO_SPIN)
    db, _, hb = carry(engine, vel, back)
    dt, _, ht = carry(engine, vel, top)
    assert db > d0 + 1.0 and hb > h0 + 0.5
    assert dt < d0 - 1.0 and ht < h0


def test_sidespin_curves_towards_w_cross_v(engine):
    vel = kick(25.0, 20.0, azimuth_deg=0.0)
    spin = np.array([[0.0, 0.0, 40.0]])  # w x v = (0, 40 * vx, 0): towards +y
    _, land, _ = carry(engine, vel, spin)
    assert land[1] > 1.0
    _, land_mirror, _ = carry(engine, vel, -spin)
    assert land_mirror[1] == pytest.approx(-land[1], rel=1e-9)


def test_spin_decays_exponentially(engine):
    spin = np.array([[10.0, -50.0, 20.0]])
    params = FlightParams(np.array([1.05]), np.array([0.445]), np.array([0.1092]), np.array([1]))
    r = engine.fly(ORIGIN, kick(28.0, 35.0), spin, params)
    expected = spin[0] * math.exp(-C.SPIN_DECAY_PER_S * r.t_f_s[0])
    np.testing.assert_allclose(r.end_omega_radps[0], expected, rtol=1e-7)


@pytest.mark.parametrize(
    ("field", "low", "high", "longer_when_high"),
    [
        ("air_density_kgpm3", 1.0, 1.205, False),
        ("mass_kg", 0.42, 0.45, True),
        ("radius_m", 0.1090, 0.1106, False),
    ],
)
def test_each_uncertain_parameter_reaches_the_flight(engine, field, low, high, longer_when_high):
    vel, spin = kick(30.0, 25.0), np.array([[-20.0, 0.0, 5.0]])
    ranges = []
    for value in (low, high):
        fields = FlightParams.nominal(1).as_dict()
        fields[field] = np.array([value])
        ranges.append(carry(engine, vel, spin, FlightParams(**fields))[0])
    assert (ranges[1] > ranges[0]) == longer_when_high
    assert abs(ranges[1] - ranges[0]) > 0.1


def test_ball_type_reaches_the_flight(engine):
    # At 20-30 m/s Teamgeist has the lowest drag coefficient and Tango12 the highest at 30 m/s.
    vel = kick(30.0, 20.0)
    ranges = [carry(engine, vel, NO_SPIN, FlightParams.nominal(1, ball_type=b))[0] for b in range(3)]
    assert ranges[1] > max(ranges[0], ranges[2]) + 0.5


def test_spin_decay_uses_the_flight_inertia_in_mujoco(mujoco_engine):
    # A heavy, large ball: its shell inertia differs from the scene ball's by 10 %, and only
    # mj_setConst makes MuJoCo use it; a wrong inertia would break exp(-eta t).
    spin = np.array([[0.0, 0.0, 60.0]])
    params = FlightParams(np.array([1.2]), np.array([0.45]), np.array([0.1106]), np.array([0]))
    r = mujoco_engine.fly(ORIGIN, kick(30.0, 60.0), spin, params)
    assert np.linalg.norm(r.end_omega_radps[0]) == pytest.approx(60.0 * math.exp(-0.05 * r.t_f_s[0]), rel=1e-7)


def test_same_seed_same_flights(engine):
    def flights(seed):
        rng = np.random.default_rng(seed)
        params = FlightParams.sample(rng, 50)
        vel = np.column_stack([rng.uniform(-15, 15, (50, 2)), rng.uniform(2, 20, 50)])
        return engine.fly(np.zeros((50, 3)), vel, rng.uniform(-30, 30, (50, 3)), params)

    a, b, c = flights(3), flights(3), flights(4)
    np.testing.assert_array_equal(a.end_state, b.end_state)
    np.testing.assert_array_equal(a.t_f_s, b.t_f_s)
    assert not np.array_equal(a.end_state, c.end_state)


def test_sampled_parameters_cover_table_3():
    p = FlightParams.sample(np.random.default_rng(0), 100_000)
    for values, (lo, hi) in [
        (p.air_density_kgpm3, C.AIR_DENSITY_RANGE_KGPM3),
        (p.mass_kg, C.MASS_RANGE_KG),
        (p.radius_m, C.RADIUS_RANGE_M),
    ]:
        assert lo <= values.min() < lo + 0.01 * (hi - lo) and hi - 0.01 * (hi - lo) < values.max() <= hi
    assert np.bincount(p.ball_type).tolist() == pytest.approx([33_333] * 3, rel=0.03)


def test_ceiling_and_time_reported(engine):
    r = engine.fly(ORIGIN, np.array([[0.0, 0.0, 34.0]]), NO_SPIN, FlightParams.nominal(1))
    assert r.event[0] == Event.CEILING
    assert r.end_pos_m[0, 2] == pytest.approx(C.CEILING_Z_M, abs=1e-9)
    assert 0.3 < r.t_f_s[0] < 0.5


def test_planes_stop_or_are_reported(engine):
    vel = kick(25.0, 25.0)  # towards +y
    params = FlightParams.nominal(1)
    r = engine.fly(ORIGIN, vel, NO_SPIN, params, planes_y_m=np.array([[9.15, 15.0]]), plane_stops=[False, True])
    assert r.event[0] == Event.PLANE and r.plane[0] == 1
    assert r.end_pos_m[0, 1] == pytest.approx(15.0, abs=1e-9)
    assert r.cross_pos_m[0, 0, 1] == pytest.approx(9.15, abs=1e-9)
    assert 0 < r.cross_t_s[0, 0] < r.t_f_s[0]
    far = engine.fly(ORIGIN, vel, NO_SPIN, params, planes_y_m=np.array([[80.0]]), plane_stops=[False])
    assert far.event[0] == Event.GROUND and np.isnan(far.cross_t_s[0, 0])


def test_zero_speed_kick_lands_at_once(engine):
    r = engine.fly(np.array([[1.0, 2.0, 0.0]]), np.zeros((1, 3)), np.array([[0, 0, 30.0]]), FlightParams.nominal(1))
    assert r.event[0] == Event.GROUND and r.t_f_s[0] == 0.0
    np.testing.assert_array_equal(r.end_pos_m, [[1.0, 2.0, 0.0]])


def test_recorded_trajectory_runs_from_take_off_to_the_end(engine):
    r = engine.fly(ORIGIN, kick(20.0, 30.0), np.array([[5.0, 0, 0]]), FlightParams.nominal(1), record=True)
    track = r.trajectories[0]
    np.testing.assert_array_equal(track[0], [0, 0, 0, 0])
    np.testing.assert_allclose(track[-1], [r.t_f_s[0], *r.end_pos_m[0]])
    assert np.all(np.diff(track[:, 0]) > 0) and len(track) == int(r.t_f_s[0] / engine.timestep_s) + 2


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"vel0_mps": np.array([[1.0, np.nan, 2.0]])}, r"vel0_mps\[0, 1\] is nan"),
        ({"omega0_radps": np.array([[np.inf, 0, 0]])}, r"omega0_radps\[0, 0\] is inf"),
        ({"pos0_m": np.zeros(3)}, r"pos0_m has shape \(3,\); expected \(n, 3\)"),
        ({"vel0_mps": np.zeros((2, 3))}, r"vel0_mps has shape \(2, 3\); expected \(1, 3\)"),
        ({"params": FlightParams.nominal(2)}, "params must be FlightParams for 1 flights"),
        ({"planes_y_m": np.array([[np.nan]]), "plane_stops": [True]}, "planes_y_m contains NaN"),
        ({"planes_y_m": np.array([[1.0, 2.0]]), "plane_stops": [True]}, r"expected \(1, 1\)"),
    ],
)
def test_bad_input_raises_a_clear_error(engine, kwargs, message):
    args = {"pos0_m": ORIGIN, "vel0_mps": kick(10, 30), "omega0_radps": NO_SPIN, "params": FlightParams.nominal(1)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        engine.fly(**args)


def test_bad_parameters_raise():
    with pytest.raises(ValueError, match="ball_type must be integers"):
        FlightParams(np.ones(1), np.ones(1), np.ones(1), np.array([3]))
    with pytest.raises(ValueError, match="mass_kg contains NaN"):
        FlightParams(np.ones(1), np.array([np.nan]), np.ones(1), np.array([0]))
    with pytest.raises(ValueError, match="unknown engine 'warp'"):
        make_engine("warp")


def test_mujoco_callback_is_restored_and_other_models_untouched(mujoco_engine):
    calls = []
    other = mujoco.MjModel.from_xml_path(str(K.SCENE_FLIGHT_XML))  # (compiling under a Python callback fails)

    def sentinel(model, data):
        calls.append(model.nbody)

    mujoco.set_mjcb_passive(sentinel)
    try:
        mujoco_engine.fly(ORIGIN, kick(10, 30), NO_SPIN, FlightParams.nominal(1))
        assert mujoco.get_mjcb_passive() is sentinel
        assert calls == []  # the engine's own model never reached the sentinel
        mujoco.mj_step(other, mujoco.MjData(other))
        assert calls == [other.nbody] * 4  # restored: it serves other models, at each RK4 stage
    finally:
        mujoco.set_mjcb_passive(None)


@pytest.mark.parametrize("scene", [*(t.scene_xml for t in TASKS.values()), K.SCENE_FLIGHT_XML], ids=lambda p: p.stem)
def test_scenes_load_without_warnings_and_fluid_off(scene):
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    for _ in range(100):
        mujoco.mj_step(model, data)
    assert all(data.warning[i].number == 0 for i in range(len(data.warning)))
    assert model.opt.density == 0 and model.opt.viscosity == 0
    ball = model.body(K.BALL_BODY)
    assert ball.inertia == pytest.approx([2 / 3 * ball.mass[0] * C.NOMINAL_RADIUS_M**2] * 3, rel=1e-4)
    assert model.geom(K.BALL_GEOM).size[0] == C.NOMINAL_RADIUS_M


@pytest.mark.parametrize("name", list(TASKS))
def test_engine_scene_can_be_a_task_scene(name):
    task = get_task(name)
    engine = MujocoEngine(scene_xml=task.scene_xml, batch_size=4)
    for body in task.scene_poses(task.reliability_states()[0], 0.0, np.zeros(3)):
        assert engine.model.body(body).mocapid[0] >= 0
    r = engine.fly(np.array([[0.0, -20.0, 0.0]]), kick(20, 30), NO_SPIN, FlightParams.nominal(1))
    assert r.event[0] == Event.GROUND
