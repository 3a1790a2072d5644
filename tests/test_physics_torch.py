"""The torch engine against the fast engine: the same end points, events and plane crossings
over the reference kick mix, float32's measured error, flights ending independently, the
device and dtype honoured, and bad input refused. Everything here runs on the CPU."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import torch

from football_bench.physics import Event, FlightParams, FlightResult, make_engine, sample_kick_mix
from football_bench.physics import constants as C
from football_bench.physics.params import N_PACKED
from football_bench.physics.torch_engine import TensorFlights, TorchEngine, pack_params
from tests.conftest import action_space_kicks, kick
from tests.test_accuracy import special_kicks

AGREEMENT_M = 1e-4
"""The torch engine (float64) and the fast engine: end points within 0.1 mm (measured: 1.5e-14 m)."""
FLOAT32_LANDING_M = 2e-4
FLOAT32_END_M = 1e-3
"""float32 against the fast engine (float64): landings within 0.2 mm, every end within 1 mm
(measured over 100,000 kicks: 0.073 mm and 0.35 mm; a ball grazing the ceiling turns a tiny
height error into a large shift of the crossing point)."""
N_MIX = 5000


@pytest.fixture(scope="module", autouse=True)
def torch_threads():
    """Restores torch's thread count, which :func:`fly_both` sets."""
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def fly_both(fast_engine, torch_engine, *args, **kwargs) -> tuple[FlightResult, FlightResult]:
    """The same kicks through both engines, torch's on one thread: the fast engine's parallel
    run resets torch's thread count to the machine's through the OpenMP runtime they share,
    and two threads thrash on a busy 2-core machine (20x slower, measured)."""
    torch.set_num_threads(1)
    flights = torch_engine.fly(*args, **kwargs)
    return fast_engine.fly(*args, **kwargs), flights


@pytest.fixture(scope="module")
def torch64() -> TorchEngine:
    return make_engine("torch")


@pytest.fixture(scope="module")
def torch32() -> TorchEngine:
    return make_engine("torch", dtype="float32")


@pytest.fixture(scope="module")
def mix():
    """The suite's reference kick mix, from the ground, with Table 3 parameters."""
    rng = np.random.default_rng(24)
    vel, spin = sample_kick_mix(rng, N_MIX)
    return np.zeros((N_MIX, 3)), vel, spin, FlightParams.sample(rng, N_MIX)


@pytest.fixture(scope="module")
def mix_flights(mix, fast_engine, torch64, torch32):
    (fast, flights64), (_, flights32) = fly_both(fast_engine, torch64, *mix), fly_both(fast_engine, torch32, *mix)
    return {fast_engine: fast, torch64: flights64, torch32: flights32}


def task_like_kicks(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Kicks from the tasks' take-off area (x in [-20, 20], y in [-25, -15]); half of them towards +y."""
    vel, spin = sample_kick_mix(rng, n)
    vel[: n // 2, 1] = np.abs(vel[: n // 2, 1])
    pos = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-25, -15, n), np.zeros(n)])
    return pos, vel, spin, FlightParams.sample(rng, n)


def assert_same_flights(a, b, end_m: float = AGREEMENT_M, time_s: float = 1e-9) -> None:
    """Same events, stopping planes and crossing pattern; end points and crossings within ``end_m``."""
    np.testing.assert_array_equal(a.event, b.event)
    np.testing.assert_array_equal(a.plane, b.plane)
    np.testing.assert_array_equal(np.isnan(a.cross_t_s), np.isnan(b.cross_t_s))
    np.testing.assert_array_equal(np.isnan(a.cross_pos_m), np.isnan(b.cross_pos_m))
    assert np.linalg.norm(a.end_pos_m - b.end_pos_m, axis=1).max() < end_m
    np.testing.assert_allclose(a.t_f_s, b.t_f_s, rtol=0, atol=time_s)
    np.testing.assert_allclose(a.cross_t_s, b.cross_t_s, rtol=0, atol=time_s)
    np.testing.assert_allclose(a.cross_pos_m, b.cross_pos_m, rtol=0, atol=end_m)


def test_reference_mix_matches_the_fast_engine(mix_flights, fast_engine, torch64):
    fast, flights = mix_flights[fast_engine], mix_flights[torch64]
    assert_same_flights(fast, flights)
    np.testing.assert_allclose(flights.end_state, fast.end_state, rtol=0, atol=1e-9)
    assert set(np.unique(fast.event)) == {Event.GROUND, Event.CEILING}


def test_float32_within_its_bound(mix_flights, fast_engine, torch32):
    fast, flights = mix_flights[fast_engine], mix_flights[torch32]
    error = np.linalg.norm(flights.end_pos_m - fast.end_pos_m, axis=1)
    assert error.max() < FLOAT32_END_M, f"kick {error.argmax()}: {error.max():.3g} m"
    assert error[fast.event == Event.GROUND].max() < FLOAT32_LANDING_M
    assert error.max() > 1e-7  # it really computed in float32
    np.testing.assert_array_equal(flights.event, fast.event)
    np.testing.assert_allclose(flights.t_f_s, fast.t_f_s, atol=1e-4)


def test_action_space_and_corner_kicks_match(fast_engine, torch64):
    rng = np.random.default_rng(31)
    vel, spin = action_space_kicks(rng, 1000)
    corner_vel, corner_spin = special_kicks()
    vel, spin = np.vstack([vel, corner_vel]), np.vstack([spin, corner_spin])
    args = (np.zeros_like(vel), vel, spin, FlightParams.sample(rng, len(vel)))
    fast, flights = fly_both(fast_engine, torch64, *args, record=True)
    assert_same_flights(fast, flights)
    for a, b in zip(fast.trajectories, flights.trajectories, strict=True):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("planes", "stops"),
    [
        (np.array([-10.0, 0.0]), [False, True]),  # a reported plane and a stopping one (the chip's wall and goal)
        (np.array([0.0]), [True]),  # the goal plane alone (the shot)
        (np.array([0.0, -10.0, -5.0]), [True, False, False]),  # two reported planes after a stopping one
        (None, []),  # no plane (the pass)
    ],
)
def test_task_planes_match_the_fast_engine(fast_engine, torch64, planes, stops):
    pos, vel, spin, params = task_like_kicks(np.random.default_rng(len(stops)), 2000)
    kwargs = {"planes_y_m": planes, "plane_stops": stops}
    fast, flights = fly_both(fast_engine, torch64, pos, vel, spin, params, **kwargs)
    assert_same_flights(fast, flights)
    if stops:
        assert (fast.event == Event.PLANE).sum() > 100
    if not all(stops):
        assert np.isfinite(fast.cross_t_s[:, ~np.array(stops)]).sum() > 100


def test_per_flight_planes_match(fast_engine, torch64):
    rng = np.random.default_rng(8)
    pos, vel, spin, params = task_like_kicks(rng, 1000)
    planes = np.column_stack([pos[:, 1] + rng.uniform(9.15, 11.0, 1000), np.zeros(1000)])
    kwargs = {"planes_y_m": planes, "plane_stops": [False, True]}
    assert_same_flights(*fly_both(fast_engine, torch64, pos, vel, spin, params, **kwargs))


def test_grazing_extrema_match(fast_engine, torch64):
    """Apexes from 1 um below to 1 cm above the ceiling between two steps, and balls that curl
    back just past a reported plane: the cases where the cubic's extremum decides the event."""
    offsets = np.concatenate([-np.logspace(-6, -2, 9), np.logspace(-6, -2, 9)])
    vz = np.sqrt(2 * C.GRAVITY_MPS2 * (C.CEILING_Z_M + offsets))
    up = np.column_stack([np.zeros((len(vz), 2)), vz])
    vacuum = FlightParams.nominal(len(vz), air_density_kgpm3=0.0)
    zero = np.zeros_like(up)
    fast, flights = fly_both(fast_engine, torch64, zero, up, zero, vacuum)
    assert_same_flights(fast, flights)
    assert fast.event.tolist() == [Event.GROUND] * 9 + [Event.CEILING] * 9

    # Sideways kicks with sidespin curl back in y; a reported plane just short of each turning point.
    n = 400
    rng = np.random.default_rng(5)
    vel = np.column_stack([rng.uniform(15, 25, n), rng.uniform(1, 3, n), rng.uniform(3, 8, n)])
    spin = np.column_stack([np.zeros((n, 2)), -rng.uniform(30, 60, n)])
    params = FlightParams.nominal(n)
    turn = fast_engine.fly(np.zeros((n, 3)), vel, spin, params, record=True)
    y_max = np.array([track[:, 2].max() for track in turn.trajectories])  # the largest sampled y
    planes = (y_max + np.resize([-1, 1], n) * np.logspace(-7, -2, n))[:, None]
    fast, flights = fly_both(
        fast_engine, torch64, np.zeros((n, 3)), vel, spin, params, planes_y_m=planes, plane_stops=[False]
    )
    assert_same_flights(fast, flights)
    assert 0 < np.isfinite(fast.cross_t_s).sum() < n


def test_timeouts_match():
    # A ceiling out of reach: straight up at 60 m/s in vacuum outlasts the 10 s cap.
    vel = np.array([[0.0, 0.0, 60.0], [3.0, 4.0, 30.0]])
    args = (np.zeros((2, 3)), vel, np.zeros((2, 3)), FlightParams.nominal(2, air_density_kgpm3=0.0))
    a, b = fly_both(make_engine("fast", ceiling_m=1e4), make_engine("torch", ceiling_m=1e4), *args, record=True)
    assert a.event.tolist() == [Event.TIMEOUT, Event.GROUND]
    assert_same_flights(a, b)
    assert [len(t) for t in b.trajectories] == [len(t) for t in a.trajectories] == [501, 307]


def test_flights_of_a_batch_end_independently(torch64):
    torch.set_num_threads(1)
    vel = np.vstack([kick(8.0, 7.0), kick(34.0, 20.0, azimuth_deg=0.0)])  # about 0.2 s and 3.7 s
    spin = np.array([[0.0, 0.0, 20.0], [0.0, -40.0, 0.0]])  # the long one with backspin
    params = FlightParams.sample(np.random.default_rng(0), 2)
    both = torch64.fly(np.zeros((2, 3)), vel, spin, params, record=True)
    assert both.t_f_s[0] < 0.25 and both.t_f_s[1] > 3.0
    for i in range(2):
        alone = torch64.fly(np.zeros((1, 3)), vel[i : i + 1], spin[i : i + 1], params[i : i + 1], record=True)
        np.testing.assert_allclose(alone.end_state[0], both.end_state[i], rtol=0, atol=1e-12)
        assert alone.t_f_s[0] == pytest.approx(both.t_f_s[i], abs=1e-12)
        np.testing.assert_allclose(alone.trajectories[0], both.trajectories[i], rtol=0, atol=1e-12)


def test_tensors_in_tensors_out(mix, torch64, torch32):
    torch.set_num_threads(1)
    pos, vel, spin, params = (a[:500] for a in mix)
    for engine in (torch64, torch32):
        rho, mass, radius = (
            torch.tensor(a, dtype=engine.dtype) for a in (params.air_density_kgpm3, params.mass_kg, params.radius_m)
        )
        packed = pack_params(rho, mass, radius, torch.as_tensor(params.ball_type))
        np.testing.assert_allclose(packed.numpy(), params.packed(), rtol=1e-7 if engine is torch32 else 0)
        out = engine.fly_tensors(*(torch.tensor(a, dtype=engine.dtype) for a in (pos, vel, spin)), packed)
        assert isinstance(out, TensorFlights)
        assert out.end_state.shape == (500, 9) and out.cross_t_s.shape == (500, 0)
        assert out.end_state.dtype == out.t_f_s.dtype == engine.dtype and out.event.dtype == torch.int8
        assert out.end_state.device == torch.device("cpu")
        via_numpy = engine.fly(pos, vel, spin, params)
        np.testing.assert_array_equal(out.numpy().end_state, via_numpy.end_state)
        np.testing.assert_array_equal(out.numpy().event, via_numpy.event)


def test_device_and_dtype_arguments():
    engine = make_engine("torch", device="cpu", dtype=torch.float32)
    assert engine.device == torch.device("cpu") and engine.dtype is torch.float32 and engine.name == "torch"
    assert make_engine("torch").dtype is torch.float64
    with pytest.raises(ValueError, match="float64 or float32"):
        make_engine("torch", dtype="float16")
    with pytest.raises(ValueError, match=r"timestep_s=0\.5"):
        make_engine("torch", timestep_s=0.5)
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match=r"torch\.cuda\.is_available"):
            make_engine("torch", device="cuda")


@pytest.mark.slow
def test_compiled_sub_step_matches_eager(mix, torch64):
    """``compile=True`` (torch.compile of the sub-step: a minute or two of compiling on a CPU)."""
    kicks = tuple(a[:1000] for a in mix)
    compiled = make_engine("torch", compile=True)
    assert compiled.compiled and not torch64.compiled
    torch.set_num_threads(1)
    assert_same_flights(compiled.fly(*kicks), torch64.fly(*kicks), end_m=1e-9)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_matches_cpu(mix, mix_flights, torch64):
    cuda = make_engine("torch", device="cuda")
    assert_same_flights(cuda.fly(*mix), mix_flights[torch64], end_m=1e-9)


def good_tensors(n: int = 2) -> dict[str, torch.Tensor]:
    params = FlightParams.nominal(n)
    return {
        "pos0_m": torch.zeros((n, 3), dtype=torch.float64),
        "vel0_mps": torch.tensor(np.repeat(kick(10, 30), n, axis=0)),
        "omega0_radps": torch.zeros((n, 3), dtype=torch.float64),
        "params": torch.tensor(params.packed()),
    }


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"vel0_mps": torch.tensor([[1.0, 0, 2], [1.0, float("nan"), 2]])}, r"vel0_mps\[1, 1\] is nan"),
        ({"omega0_radps": torch.tensor([[0.0, 0, 0], [float("inf"), 0, 0]])}, r"omega0_radps\[1, 0\] is inf"),
        ({"pos0_m": torch.zeros(3)}, r"pos0_m has shape \(3,\); expected \(n, 3\)"),
        ({"vel0_mps": torch.zeros((3, 3))}, r"vel0_mps has shape \(3, 3\); expected \(2, 3\)"),
        ({"params": torch.zeros((2, 4))}, rf"params has shape \(2, 4\); expected \(2, {N_PACKED}\)"),
        ({"params": torch.zeros((2, N_PACKED))}, "mass and radius > 0"),
        ({"planes_y_m": torch.tensor([float("nan")]), "plane_stops": [True]}, "planes_y_m contains NaN"),
        ({"planes_y_m": torch.zeros((2, 2)), "plane_stops": [True]}, r"expected \(2, 1\)"),
    ],
)
def test_bad_tensors_raise_a_clear_error(torch64, change, message):
    args = good_tensors() | change
    with pytest.raises(ValueError, match=message):
        torch64.fly_tensors(**args)


def test_torch_is_imported_only_for_the_torch_engine():
    """Importing the physics (and flying the fast engine) leaves torch out; without torch, asking
    for the torch engine says what to install."""
    code = (
        "import sys, numpy as np; from football_bench.physics import FlightParams, make_engine;"
        "make_engine('fast').fly(np.zeros((1, 3)), np.ones((1, 3)), np.zeros((1, 3)), FlightParams.nominal(1));"
        "print('torch' in sys.modules); sys.modules['torch'] = None\n"
        "try: make_engine('torch')\nexcept ImportError as exc: print(exc)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines()[0] == "False"
    assert "the torch engine needs torch" in out and "install football-bench[rl]" in out
