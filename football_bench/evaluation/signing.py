"""Signed verification (SPEC §10): Ed25519 signatures on verified result documents.

The signing key lies outside the repository beside the hidden seed (``<seed file>.ed25519``,
made by ``football-bench leaderboard register-seed``); the public key is committed as
``leaderboard/verify_key.pub``. A signature covers the canonical JSON of everything in the
document but ``content_hash`` and ``signature``, so no field can change without breaking it.
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
from pathlib import Path
from typing import Any

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from football_bench.constants import REPO_ROOT
from football_bench.evaluation.results import seal

PUBLIC_KEY_PATH = REPO_ROOT / "leaderboard" / "verify_key.pub"
ALGORITHM = "ed25519"


class SignatureError(ValueError):
    """A signature that is missing, malformed or does not check."""


def key_path_for(seed_file: str | Path) -> Path:
    """Where the signing key lies: beside the hidden seed's file."""
    seed_file = Path(seed_file)
    return seed_file.with_name(seed_file.name + ".ed25519")


def _outside_repository(path: Path, what: str) -> Path:
    path = path.resolve()
    if path.is_relative_to(REPO_ROOT):
        raise ValueError(f"{what} {path} lies inside the repository; keep it outside, never commit it.")
    return path


def generate_key(path: str | Path) -> Ed25519PrivateKey:
    """A new signing key written to ``path`` (outside the repository, owner-only, never overwritten)."""
    path = _outside_repository(Path(path), "signing key")
    key = Ed25519PrivateKey.generate()
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "wb") as f:
        f.write(pem)
    return key


def load_signing_key(path: str | Path) -> Ed25519PrivateKey:
    """The signing key at ``path`` (outside the repository)."""
    path = _outside_repository(Path(path), "signing key")
    try:
        key = serialization.load_pem_private_key(path.read_bytes(), password=None)
    except FileNotFoundError:
        raise ValueError(
            f"no signing key at {path}; `football-bench leaderboard register-seed` makes one beside the hidden seed."
        ) from None
    except IsADirectoryError:
        raise ValueError(f"signing key {path} is a folder; give the key's PEM file.") from None
    except ValueError:
        raise ValueError(f"{path} is not a PEM private key (empty or damaged); give the Ed25519 key's file.") from None
    if not isinstance(key, Ed25519PrivateKey):
        raise ValueError(f"{path} is not an Ed25519 private key.")
    return key


def public_key_bytes(key: Ed25519PrivateKey | Ed25519PublicKey) -> bytes:
    """The raw 32-byte public key."""
    public = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    return public.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def write_public_key(key: Ed25519PrivateKey, path: str | Path = PUBLIC_KEY_PATH) -> Path:
    path = Path(path)
    path.write_text(base64.b64encode(public_key_bytes(key)).decode() + "\n")
    return path


def committed_public_key(path: str | Path = PUBLIC_KEY_PATH) -> bytes | None:
    """The leaderboard's public key, or None when none is registered."""
    path = Path(path)
    if not path.is_file():
        return None
    raw = base64.b64decode(path.read_text().strip(), validate=True)
    if len(raw) != 32:
        raise SignatureError(f"{path}: not a 32-byte Ed25519 public key.")
    return raw


def key_id(public: bytes) -> str:
    return hashlib.sha256(public).hexdigest()[:16]


def _signed_bytes(doc: dict[str, Any]) -> bytes:
    body = {k: v for k, v in doc.items() if k not in ("content_hash", "signature")}
    return json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def sign(doc: dict[str, Any], key: Ed25519PrivateKey) -> dict[str, Any]:
    """The document with its ``signature`` set, sealed again (its content hash covers the signature)."""
    body = {k: v for k, v in doc.items() if k not in ("content_hash", "signature")}
    signature = {
        "algorithm": ALGORITHM,
        "key_id": key_id(public_key_bytes(key)),
        "value": base64.b64encode(key.sign(_signed_bytes(body))).decode(),
    }
    return seal({**body, "signature": signature})


def check_signature(doc: dict[str, Any], public_key: bytes | None = None) -> None:
    """Raise :class:`SignatureError` unless ``doc`` carries a valid signature of ``public_key``
    (default: the committed ``leaderboard/verify_key.pub``)."""
    public_key = committed_public_key() if public_key is None else public_key
    if public_key is None:
        raise SignatureError("no public key is registered (leaderboard/verify_key.pub); nothing can be verified.")
    signature = doc.get("signature")
    if not isinstance(signature, dict) or signature.get("algorithm") != ALGORITHM:
        raise SignatureError("the result carries no Ed25519 signature: only `leaderboard verify` makes verified ones.")
    if signature.get("key_id") != key_id(public_key):
        raise SignatureError("the result was signed with another key than the leaderboard's.")
    try:
        raw = base64.b64decode(str(signature.get("value")), validate=True)
        Ed25519PublicKey.from_public_bytes(public_key).verify(raw, _signed_bytes(doc))
    except (InvalidSignature, ValueError):
        raise SignatureError("the result's signature does not match its content: it was changed or forged.") from None
