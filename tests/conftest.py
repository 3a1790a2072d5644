"""Shared fixtures: the engines (built once per session), kick generators, and the
submission service's secrets and PostgreSQL server."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from football_bench.physics import Engine, FastEngine, MujocoEngine, make_engine


@pytest.fixture(scope="session")
def fast_engine() -> FastEngine:
    return FastEngine()


@pytest.fixture(scope="session")
def mujoco_engine() -> MujocoEngine:
    return MujocoEngine()


@pytest.fixture(scope="session")
def torch_engine() -> Engine:
    return make_engine("torch")


@pytest.fixture(scope="session", params=["fast", "mujoco", "torch"])
def engine(request: pytest.FixtureRequest) -> Engine:
    return request.getfixturevalue(f"{request.param}_engine")


@pytest.fixture
def one_torch_thread():
    """Small networks train fastest on one thread (and two threads thrash on a busy 2-core machine)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="session")
def keys(tmp_path_factory):
    """The submission service's hidden seed and signing key, registered in a scratch leaderboard folder."""
    from tests.service import make_secrets

    return make_secrets(tmp_path_factory.mktemp("secrets"))


@pytest.fixture(scope="session")
def postgres():
    """A PostgreSQL server of the tests' own (Debian's package), started when a test first needs it."""
    from tests.service import Postgres

    server = Postgres()
    yield server
    server.stop()


def action_space_kicks(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Velocities and spins over the whole action space: speed 0-34 m/s in any upward
    direction, spin 0-62.8 rad/s about any axis."""
    direction = rng.normal(size=(n, 3))
    direction[:, 2] = np.abs(direction[:, 2])
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return direction * rng.uniform(0, 34, (n, 1)), axis * rng.uniform(0, 62.8, (n, 1))


def kick(speed: float, elevation_deg: float, azimuth_deg: float = 90.0) -> np.ndarray:
    """One velocity (1, 3) [m/s] from speed, elevation and azimuth (90 deg = +y)."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    return speed * np.array([[np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]])
