"""Result files: the versioned JSON document of an evaluation, validated on write and on
read, with a content hash, written atomically (a temporary file renamed into place)."""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from functools import cache
from pathlib import Path
from typing import Any

import jsonschema

from football_bench.tasks import TASKS, known_tasks

SCHEMA_PATH = Path(__file__).with_name("result.schema.json")
SCHEMA_NAME = "football-bench/result"
SCHEMA_VERSION = 1
MAX_RESULT_BYTES = 4 << 20
"""A result file is at most 4 MiB (a full public-seed result is about 0.2 MiB)."""
RESULT_MODE = 0o644
"""Result files are public: readable by all, writable by their owner."""


class ResultFileError(Exception):
    """A result file that cannot be used; the message says why."""


@cache
def _validator() -> jsonschema.protocols.Validator:
    schema = json.loads(SCHEMA_PATH.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def content_hash(doc: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON of everything but ``content_hash`` (NaN or infinity refused)."""
    body = {k: v for k, v in doc.items() if k != "content_hash"}
    try:
        text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except ValueError:
        raise ResultFileError("the result holds a NaN or infinite number; every number must be finite.") from None
    return hashlib.sha256(text.encode()).hexdigest()


def validate(doc: dict[str, Any], origin: str = "result") -> None:
    """Raise :class:`ResultFileError` naming the first field that breaks the schema, or the task when it is
    none of ``TASKS`` (the schema leaves the list of tasks to the registry)."""
    error = jsonschema.exceptions.best_match(_validator().iter_errors(doc))
    if error is not None:
        where = "/".join(str(p) for p in error.absolute_path) or "(top level)"
        raise ResultFileError(f"{origin}: {where}: {error.message}")
    if not any(doc["task"]["id"] == task.id for task in TASKS.values()):
        raise ResultFileError(f"{origin}: task/id: {doc['task']['id']!r} is no task; known tasks: {known_tasks()}.")


def seal(doc: dict[str, Any]) -> dict[str, Any]:
    """The document with its content hash set, validated."""
    sealed = {**doc, "content_hash": content_hash(doc)}
    validate(sealed)
    return sealed


def write_result(doc: dict[str, Any], path: str | Path) -> Path:
    """Validate and write ``doc`` to ``path`` atomically: an existing file is replaced only by a
    complete, valid one, and an interrupted write leaves no partial file behind. The file's mode is
    :data:`RESULT_MODE`."""
    path = Path(path)
    sealed = seal(doc)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, RESULT_MODE)  # mkstemp makes it owner-only; a result is for sharing
        with os.fdopen(fd, "w") as f:
            json.dump(sealed, f, indent=1, sort_keys=True)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number a result may hold")


def read_result(path: str | Path) -> dict[str, Any]:
    """Load a result file (at most :data:`MAX_RESULT_BYTES`, finite numbers only), check its
    schema and its content hash."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            data = f.read(MAX_RESULT_BYTES + 1)
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such result file.") from None
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot be read ({exc.strerror}).") from None
    if len(data) > MAX_RESULT_BYTES:
        raise ResultFileError(f"{path}: larger than {MAX_RESULT_BYTES >> 20} MiB; a result file is far smaller.")
    try:
        doc = json.loads(data, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}).") from None
    except RecursionError:
        raise ResultFileError(f"{path}: nested too deep for a result file.") from None
    except (ValueError, UnicodeDecodeError) as exc:
        raise ResultFileError(f"{path}: {exc}; every number must be finite.") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA_NAME:
        raise ResultFileError(f'{path}: not a football-bench result (no "schema": "{SCHEMA_NAME}").')
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise ResultFileError(
            f"{path}: schema version {doc.get('schema_version')}; this football-bench reads version {SCHEMA_VERSION}."
        )
    validate(doc, str(path))
    if doc["content_hash"] != content_hash(doc):
        raise ResultFileError(f"{path}: content hash mismatch: the file was changed after it was written.")
    return doc
