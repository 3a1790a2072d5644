"""Hyperparameter dataclasses from TOML files: unknown keys refused, command-line overrides on top."""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")
CONFIG_DIR = Path(__file__).with_name("configs")


def from_toml(cls: type[T], path: str | Path, what: str, **overrides: Any) -> T:
    """``cls`` from the TOML file ``path``; ``overrides`` that are not None replace its values."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such {what} config file.")
    try:
        values = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc}).") from None
    unknown = set(values) - {f.name for f in dataclasses.fields(cls)}
    if unknown:
        raise ValueError(f"{path}: unknown {what} settings {sorted(unknown)}.")
    return cls(**{**values, **{k: v for k, v in overrides.items() if v is not None}})
