"""The evaluation protocol of SPEC §7: seeds, test states, reliability states.

Every random stream of an evaluation comes from one integer seed: the public seed below for
self-reported results, or a hidden seed for verified ones, which never enters the repository.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from football_bench.constants import REPO_ROOT
from football_bench.physics.flight import DEFAULT_TIMESTEP_S
from football_bench.tasks import Task
from football_bench.tasks.chip_v0 import WALL_HALF_HEIGHT_M

PUBLIC_SEED = 2023
"""The public evaluation seed: the official test states are the same on every machine."""
N_TEST = 1000
N_RELIABILITY_FLIGHTS = 200
N_R50_STATES = 50
OFFICIAL_ENGINE = {"name": "fast", "timestep_s": DEFAULT_TIMESTEP_S}
"""The engine that leaderboard entries are flown with (the MuJoCo engine agrees with it to 0.1 mm)."""
HIDDEN_SEED_ENV = "FOOTBALL_BENCH_HIDDEN_SEED"
HIDDEN_SEED_FILE_ENV = "FOOTBALL_BENCH_HIDDEN_SEED_FILE"
MIN_HIDDEN_SEED_BITS = 64
_TASK_KEYS = {"pass": 1, "chip": 2, "shot": 3}
_STREAMS = ("test_states", "test_flights", "reliability_flights", "r50_states", "r50_flights", "agent")


@dataclass(frozen=True)
class Seed:
    """An evaluation seed: ``kind`` is ``"public"`` or ``"hidden"``; a hidden value is never written out."""

    value: int
    kind: str

    @property
    def fingerprint(self) -> str:
        """SHA-256 of the seed: results on the same seed share it; it does not reveal the seed."""
        return hashlib.sha256(f"football-bench-seed:{self.value}".encode()).hexdigest()

    def streams(self, task: Task) -> dict[str, np.random.Generator]:
        """Independent generators for each part of the protocol, per task."""
        children = np.random.SeedSequence([self.value, _TASK_KEYS[task.name]]).spawn(len(_STREAMS))
        return {name: np.random.default_rng(child) for name, child in zip(_STREAMS, children, strict=True)}


PUBLIC = Seed(PUBLIC_SEED, "public")


def hidden_seed(seed_file: str | Path | None = None) -> Seed:
    """The hidden seed, from ``FOOTBALL_BENCH_HIDDEN_SEED``, or from a file (``seed_file`` or
    ``FOOTBALL_BENCH_HIDDEN_SEED_FILE``) that lies outside the repository."""
    text, origin = os.environ.get(HIDDEN_SEED_ENV), HIDDEN_SEED_ENV
    if text is None:
        path = seed_file or os.environ.get(HIDDEN_SEED_FILE_ENV)
        if path is None:
            raise ValueError(
                f"no hidden seed: set {HIDDEN_SEED_ENV}, or {HIDDEN_SEED_FILE_ENV} / --hidden-seed-file to a file "
                "outside the repository holding one integer (make one: python -c 'import secrets; "
                "print(secrets.randbits(128))')."
            )
        path = Path(path).resolve()
        if path.is_relative_to(REPO_ROOT):
            raise ValueError(f"hidden seed file {path} lies inside the repository; keep it outside, never commit it.")
        if not path.is_file():
            raise ValueError(f"hidden seed file {path} does not exist.")
        text, origin = path.read_text(), str(path)
    try:
        value = int(text.strip())
    except ValueError:
        raise ValueError(f"hidden seed from {origin} is not an integer.") from None
    if value.bit_length() < MIN_HIDDEN_SEED_BITS or value < 0:
        raise ValueError(
            f"hidden seed from {origin} has {value.bit_length()} bits; use a non-negative integer of at least "
            f"{MIN_HIDDEN_SEED_BITS} bits so that it cannot be guessed from its fingerprint."
        )
    return Seed(value, "hidden")


def hidden_seed_path(seed_file: str | Path | None = None) -> Path | None:
    """The hidden seed's file, from ``seed_file`` or ``FOOTBALL_BENCH_HIDDEN_SEED_FILE`` (None if neither)."""
    path = seed_file or os.environ.get(HIDDEN_SEED_FILE_ENV)
    return None if path is None else Path(path).resolve()


def reliability_states(task: Task) -> np.ndarray:
    """SPEC §7's reliability states. Pass: ball at (0, -20, 0), runner at 6 m/s along +x, -x,
    +y, -y. Chip: ball at (-10, -20, 0), wall 9.15 m away on the line to the goal, dr = 1, 2, 3."""
    if task.name == "pass":
        return np.array([[0.0, -20.0, 0.0, vx, vy] for vx, vy in ((6, 0), (-6, 0), (0, 6), (0, -6))])
    if task.name == "shot":
        return np.array([[0.0, -20.0, 0.0, 0.0], [-12.0, -22.0, 0.0, -0.5], [12.0, -25.0, 0.0, 1.0]])
    ball = np.array([-10.0, -20.0])
    wall = ball + 9.15 * (-ball) / np.linalg.norm(ball)
    return np.array([[*ball, 0.0, dr, *wall, WALL_HALF_HEIGHT_M] for dr in (1.0, 2.0, 3.0)])


def reliability_labels(task: Task) -> list[str]:
    if task.name == "pass":
        return ["runner +x", "runner -x", "runner +y", "runner -y"]
    if task.name == "shot":
        return ["(0, -20) keeper 0", "(-12, -22) keeper -0.5", "(12, -25) keeper 1"]
    return ["dr=1 (-x side)", "dr=2 (over)", "dr=3 (+x side)"]
