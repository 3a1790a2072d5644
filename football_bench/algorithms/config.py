"""Hyperparameter dataclasses from TOML files: unknown keys refused, command-line overrides on top."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar, Self

CONFIG_DIR = Path(str(resources.files(__package__) / "configs"))
"""The default TOML configs, shipped inside the package."""


def irrl_config_path(task: str, setting: str = "fast") -> Path:
    """Where a task's default IRRL config of ``setting`` is: ``irrl_<task>.toml`` for ``fast``, else
    ``irrl_<task>_<setting>.toml`` (the naming rule that makes a task's configs its own)."""
    return CONFIG_DIR / f"irrl_{task}{'' if setting == 'fast' else f'_{setting}'}.toml"


def irrl_settings(task: str) -> list[str]:
    """The IRRL settings the task ``task`` (short name) has configs for, sorted."""
    others = [p.stem.removeprefix(f"irrl_{task}_") for p in CONFIG_DIR.glob(f"irrl_{task}_*.toml")]
    return sorted((["fast"] if irrl_config_path(task).is_file() else []) + others)


@dataclass
class RunConfig:
    """What every training run has: its task, seed, budgets, network widths and validation."""

    KIND: ClassVar[str] = "training"

    task: str = ""
    """Task short name (a key of ``football_bench.tasks.TASKS``); a baseline's config leaves it to ``--task``."""
    seed: int = 0
    """Seeds the learner's networks, its state draws, exploration and flights."""
    total_samples: int = 300_000
    """Training states before stopping."""
    time_budget_s: float = 900.0
    """Wall-clock budget of training; whichever of the two budgets comes first stops the run."""
    hidden: list[int] = field(default_factory=lambda: [512, 384])
    """Hidden layer widths of every network (about 200k parameters each, Table 1)."""
    eval_every_samples: int = 10_000
    """Validation interval, in training states."""
    n_validation_states: int = 1_000
    validation_seed: int = 77
    """Validation states and flights: their own seed, never the test seed."""
    engine: str = "fast"

    @classmethod
    def from_toml(cls, path: str | Path, **overrides: Any) -> Self:
        """The config of the TOML file ``path``; ``overrides`` that are not None replace its values."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"{path}: no such {cls.KIND} config file.")
        try:
            values = tomllib.loads(path.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML ({exc}).") from None
        return cls.from_dict(values, str(path), **overrides)

    @classmethod
    def from_dict(cls, values: dict[str, Any], origin: str, **overrides: Any) -> Self:
        """The config of ``values`` (read from ``origin``, named in errors); unknown keys are refused."""
        unknown = set(values) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"{origin}: unknown {cls.KIND} settings {sorted(unknown)}.")
        return cls(**{**values, **{k: v for k, v in overrides.items() if v is not None}})
