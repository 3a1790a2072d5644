"""The evaluation protocol of SPEC §7: seeds and their streams, the protocol's sizes (each task owns
its reliability states, ``Task.reliability_states``).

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
from football_bench.physics.aero import DEFAULT_AERO
from football_bench.physics.flight import DEFAULT_TIMESTEP_S
from football_bench.tasks import Task

PUBLIC_SEED = 2023
"""The public evaluation seed: the official test states are the same on every machine."""
N_TEST = 1000
N_RELIABILITY_FLIGHTS = 200
N_R50_STATES = 50
OFFICIAL_ENGINE = {"name": "fast", "timestep_s": DEFAULT_TIMESTEP_S, "aero": DEFAULT_AERO}
"""The engine and aerodynamic model that leaderboard entries are flown with (the MuJoCo engine agrees with the fast
one to 0.1 mm); a result that names no model was flown with the default."""
HIDDEN_SEED_ENV = "FOOTBALL_BENCH_HIDDEN_SEED"
HIDDEN_SEED_FILE_ENV = "FOOTBALL_BENCH_HIDDEN_SEED_FILE"
MIN_HIDDEN_SEED_BITS = 64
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
        """Independent generators for each part of the protocol, per task (keyed by ``Task.seed_key``)."""
        children = np.random.SeedSequence([self.value, task.seed_key]).spawn(len(_STREAMS))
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
        if path.is_dir():
            raise ValueError(f"hidden seed file {path} is a folder; give the file holding the seed.")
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
