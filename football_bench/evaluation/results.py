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

SCHEMA_PATH = Path(__file__).with_name("result.schema.json")
SCHEMA_NAME = "football-bench/result"
SCHEMA_VERSION = 1


class ResultFileError(Exception):
    """A result file that cannot be used; the message says why."""


@cache
def _validator() -> jsonschema.protocols.Validator:
    schema = json.loads(SCHEMA_PATH.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def content_hash(doc: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON of everything but ``content_hash``."""
    body = {k: v for k, v in doc.items() if k != "content_hash"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def validate(doc: dict[str, Any], origin: str = "result") -> None:
    """Raise :class:`ResultFileError` naming the first field that breaks the schema."""
    error = jsonschema.exceptions.best_match(_validator().iter_errors(doc))
    if error is not None:
        where = "/".join(str(p) for p in error.absolute_path) or "(top level)"
        raise ResultFileError(f"{origin}: {where}: {error.message}")


def seal(doc: dict[str, Any]) -> dict[str, Any]:
    """The document with its content hash set, validated."""
    sealed = {**doc, "content_hash": content_hash(doc)}
    validate(sealed)
    return sealed


def write_result(doc: dict[str, Any], path: str | Path) -> Path:
    """Validate and write ``doc`` to ``path`` atomically: an existing file is replaced only by a
    complete, valid one, and an interrupted write leaves no partial file behind."""
    path = Path(path)
    sealed = seal(doc)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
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


def read_result(path: str | Path) -> dict[str, Any]:
    """Load a result file, check its schema and its content hash."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultFileError(f"{path}: no such result file.") from None
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno}).") from None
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
