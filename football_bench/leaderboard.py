"""The leaderboard: entries (result files), their checks, verification on the hidden seed,
and the generated ``leaderboard/README.md`` and static site.

Entries live in ``leaderboard/entries/<task>/<slug>.<self|verified>.json``, the slug derived
from the agent's name. A self-reported entry is evaluated on the public seed and accepted
when its figures follow from its per-state outcomes; a verified one was evaluated in the
sandbox on the hidden seed, whose SHA-256 fingerprint alone is registered in
``leaderboard/hidden_seed.sha256``, and signed by the verifier's key, whose public half is
``leaderboard/verify_key.pub``. Submitted files are data: sizes, numbers, names and signatures
are checked before anything is written, and names are escaped wherever they are shown.
Everything under ``leaderboard/README.md`` and ``leaderboard/site/`` is generated: building
twice gives the same bytes.
"""

from __future__ import annotations

import html
import math
import os
import re
import secrets
import shutil
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from football_bench.constants import REPO_ROOT
from football_bench.evaluation.harness import metrics_from_outcomes, rate_summary
from football_bench.evaluation.protocol import (
    HIDDEN_SEED_ENV,
    N_R50_STATES,
    N_RELIABILITY_FLIGHTS,
    N_TEST,
    OFFICIAL_ENGINE,
    PUBLIC,
    hidden_seed,
    hidden_seed_path,
)
from football_bench.evaluation.results import ResultFileError, read_result, write_result
from football_bench.evaluation.signing import (
    SignatureError,
    check_signature,
    committed_public_key,
    generate_key,
    key_path_for,
    load_signing_key,
    public_key_bytes,
    write_public_key,
)
from football_bench.evaluation.stats import wilson_interval
from football_bench.tasks import ACTION_DIM, TASKS, Task, get_task
from football_bench.version import BENCHMARK_VERSION

LEADERBOARD_DIR = REPO_ROOT / "leaderboard"


class SubmitError(ValueError):
    """A result that the leaderboard refuses; the message says why."""


@dataclass(frozen=True)
class Entry:
    doc: dict[str, Any]
    path: Path

    @property
    def verified(self) -> bool:
        return self.doc["seed"]["kind"] == "hidden"

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.doc["task"]["id"], self.doc["agent"]["name"], "verified" if self.verified else "self")


def registered_fingerprint(root: Path | None = None) -> str | None:
    root = LEADERBOARD_DIR if root is None else root
    path = root / "hidden_seed.sha256"
    return path.read_text().strip() if path.is_file() else None


MAX_NAME_CHARS = 64
_SLUG_DROP = re.compile(r"[^a-z0-9._-]+")


def slug(name: str) -> str:
    """The file-name form of an agent's name: ``[a-z0-9._-]``, at most 64 characters. A name is
    data: one that is empty, too long, holds control characters or gives no slug is refused."""
    if not isinstance(name, str) or not name.strip():
        raise SubmitError("the agent's name is empty; set `name` on the agent class.")
    if len(name) > MAX_NAME_CHARS:
        raise SubmitError(f"the agent's name has {len(name)} characters; at most {MAX_NAME_CHARS} are allowed.")
    if not name.isprintable():
        raise SubmitError(f"the agent's name {name!r} holds control characters (newlines, tabs); use plain text.")
    out = _SLUG_DROP.sub("-", name.lower()).strip("-.")
    if not out or set(out) <= {".", "-", "_"}:
        raise SubmitError(f"the agent's name {name!r} has no letters or digits to name its entry by.")
    return out


def _close(a: object, b: object) -> bool:
    """Figures equal up to float rounding (lists and dicts compared element by element)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, int | float) and isinstance(b, int | float) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


RELIABILITY_TOLERANCE = 2
"""Flights per reliability state that may land otherwise when flown again (a kick at the edge of
success, on another CPU's floating point)."""


def _fly_reliability_again(task: Task, rel: dict[str, Any]) -> None:
    """A public-seed result records its reliability actions: fly them again on the public seed's
    reliability flights and check the successes it claims."""
    actions = np.asarray(rel["actions"], dtype=np.float64)
    states = np.asarray(rel["states"], dtype=np.float64)
    if actions.shape != (len(states), ACTION_DIM) or not np.all(np.abs(actions) <= 1.0):
        raise SubmitError(f"its reliability actions are not {len(states)} actions in [-1, 1].")
    flights = PUBLIC.streams(task)["reliability_flights"]
    outcome, _ = task.fly(states, actions, flights, N_RELIABILITY_FLIGHTS, engine=OFFICIAL_ENGINE["name"])
    flown = outcome.success.sum(axis=1)
    if np.any(np.abs(flown - np.asarray(rel["successes"])) > RELIABILITY_TOLERANCE):
        raise SubmitError(
            f"its reliability successes {rel['successes']} are not what its own actions earn when flown again on the "
            f"public seed ({flown.tolist()})."
        )


def _check_figures(doc: dict[str, Any]) -> None:
    """A self-reported result's metrics must follow from its per-state outcomes; a verified one's
    (which holds aggregates only) must at least agree with themselves."""
    task = get_task(doc["task"]["id"])
    metrics, labels = doc["metrics"], list(task.reliability_labels)
    per_state = doc.get("per_state")
    if per_state is not None:
        test, rel, r50 = per_state["test"], per_state["reliability"], per_state["r50"]
        other = test.get("success_other_aero", {})
        if {len(x) for x in [*(test[k] for k in ("success", "reward", "t_s", "event")), *other.values()]} != {N_TEST}:
            raise SubmitError(f"its per-state test outcomes are not {N_TEST} of each kind.")
        if OFFICIAL_ENGINE["aero"] in other:
            raise SubmitError(f"it counts {OFFICIAL_ENGINE['aero']}, the model it was scored under, among the others.")
        if not _close(rel["states"], task.reliability_states().tolist()):
            raise SubmitError(f"its reliability states are not {task.id}'s.")
        if len(rel["successes"]) != len(labels) or len(r50["successes"]) != N_R50_STATES:
            raise SubmitError("its reliability or R_r@50 outcomes have the wrong number of states.")
        if any(k > N_RELIABILITY_FLIGHTS for k in rel["successes"] + r50["successes"]):
            raise SubmitError(f"it counts more than {N_RELIABILITY_FLIGHTS} successes for one state.")
        _fly_reliability_again(task, rel)
        expected = metrics_from_outcomes(per_state, N_RELIABILITY_FLIGHTS, labels)
    else:
        n = metrics["successes"]
        rel_rates, r50_rates = metrics["R_r"]["rates"], metrics["R_r50"]["rates"]
        if len(rel_rates) != len(labels) or len(r50_rates) != N_R50_STATES or n > N_TEST:
            raise SubmitError("its reliability, R_r@50 or success counts do not fit the protocol.")
        expected = {
            **metrics,
            "Re": n / N_TEST,
            "Re_ci95": list(wilson_interval(n, N_TEST)),
            "R_r": {"labels": labels, **rate_summary(np.asarray(rel_rates, dtype=np.float64))},
            "R_r50": rate_summary(np.asarray(r50_rates, dtype=np.float64)),
        }
        if sum(metrics["events"].values()) != N_TEST:
            raise SubmitError(f"its flight events do not add up to {N_TEST}.")
    for key, value in expected.items():
        if not _close(metrics.get(key), value):
            raise SubmitError(f"its {key} does not follow from its outcomes (it says {metrics.get(key)!r}).")


def check_result(doc: dict[str, Any], root: Path | None = None) -> None:
    """Every check an entry must pass beyond its schema and content hash (which ``read_result``
    checks): version, the official protocol and engine, the seed, figures that follow from the
    outcomes, a valid name, and for a verified entry the sandbox and a valid signature."""
    root = LEADERBOARD_DIR if root is None else root
    if doc["benchmark_version"] != BENCHMARK_VERSION:
        raise SubmitError(
            f"benchmark version {doc['benchmark_version']}; this leaderboard ranks version "
            f"{BENCHMARK_VERSION}. Re-evaluate with this football-bench."
        )
    official = {"n_test": N_TEST, "n_reliability_flights": N_RELIABILITY_FLIGHTS, "n_r50_states": N_R50_STATES}
    if doc["protocol"] != official:
        raise SubmitError(f"protocol {doc['protocol']}, not the official {official}.")
    if {"aero": OFFICIAL_ENGINE["aero"], **doc["engine"]} != OFFICIAL_ENGINE:
        raise SubmitError(f"engine {doc['engine']}, not the official {OFFICIAL_ENGINE}.")
    slug(doc["agent"]["name"])
    seed = doc["seed"]
    if seed["kind"] == "public" and seed["fingerprint"] != PUBLIC.fingerprint:
        raise SubmitError(f"evaluated on seed {seed['value']}, not the public test seed {PUBLIC.value}.")
    if seed["kind"] == "hidden":
        if seed["fingerprint"] != registered_fingerprint(root):
            raise SubmitError("evaluated on a hidden seed that is not the leaderboard's.")
        if doc.get("isolation") not in ("sandbox", "process"):
            raise SubmitError("a verified result must come from an agent process (`leaderboard verify`).")
        public_key = committed_public_key(root / "verify_key.pub")
        if public_key is None:
            raise SubmitError(f"no public key is registered ({root / 'verify_key.pub'}); nothing can be verified.")
        try:
            check_signature(doc, public_key)
        except SignatureError as exc:
            raise SubmitError(str(exc)) from None
    _check_figures(doc)


def entries(root: Path | None = None, on_refused: Callable[[Path, str], None] | None = None) -> list[Entry]:
    """The entries that pass every check; a file that fails one is left out (and reported to ``on_refused``)."""
    root = LEADERBOARD_DIR if root is None else root
    found = []
    for path in sorted((root / "entries").glob("*/*.json")):
        try:
            doc = read_result(path)
            check_result(doc, root)
        except (ResultFileError, SubmitError) as exc:
            if on_refused is not None:
                on_refused(path, str(exc))
            continue
        found.append(Entry(doc, path))
    return sorted(found, key=lambda e: e.key)


def _report_refused(path: Path, reason: str) -> None:
    print(f"leaderboard: left out {path}: {reason}", file=sys.stderr)


def submit(result_path: str | Path, root: Path | None = None) -> Path:
    """Check a result file and add it to the entries; returns the entry's path. Nothing is
    written unless every check passes."""
    root = LEADERBOARD_DIR if root is None else root
    doc = read_result(result_path)  # size, finite numbers, schema and content hash
    try:
        check_result(doc, root)
    except SubmitError as exc:
        raise SubmitError(f"{result_path}: {exc}") from None
    entry = Entry(doc, Path())
    kind = "verified" if entry.verified else "self"
    name = slug(doc["agent"]["name"])
    target = root / "entries" / get_task(doc["task"]["id"]).name / f"{name}.{kind}.json"
    for other in entries(root):
        if other.doc["content_hash"] == doc["content_hash"] or other.key == entry.key or other.path == target:
            raise SubmitError(
                f"{result_path}: {other.doc['agent']['name']} already holds the {kind} entry {other.path.name} for "
                f"{entry.key[0]}; remove it first to replace it, or give the agent another name."
            )
    if target.exists():
        raise SubmitError(f"{result_path}: {target.name} exists (and fails the checks); remove it first.")
    write_result(doc, target)
    return target


def register_seed(seed_file: str | Path | None, root: Path | None = None) -> list[str]:
    """Register the leaderboard's hidden seed and signing key: both are made when missing (outside
    the repository, owner-only), and their public parts (the seed's fingerprint, the public key)
    are written into the leaderboard. Returns what was done, line by line."""
    root = LEADERBOARD_DIR if root is None else root
    path = hidden_seed_path(seed_file)
    if path is None or os.environ.get(HIDDEN_SEED_ENV):
        raise ValueError(
            "register-seed keeps the seed in a file: pass --hidden-seed-file FILE (outside the repository; made when "
            f"missing) and leave {HIDDEN_SEED_ENV} unset."
        )
    if path.is_relative_to(REPO_ROOT):
        raise ValueError(f"hidden seed file {path} lies inside the repository; keep it outside, never commit it.")
    done = []
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        with os.fdopen(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600), "w") as f:
            f.write(f"{secrets.randbits(128)}\n")
        done.append(f"new hidden seed written to {path}")
    seed = hidden_seed(path)
    key_file = key_path_for(path)
    if key_file.exists():
        key = load_signing_key(key_file)
    else:
        key = generate_key(key_file)
        done.append(f"new Ed25519 signing key written to {key_file}")
    (root / "hidden_seed.sha256").write_text(seed.fingerprint + "\n")
    write_public_key(key, root / "verify_key.pub")
    done.append(f"registered: {root / 'hidden_seed.sha256'} and {root / 'verify_key.pub'} (the secrets stay outside)")
    return done


def verifier_key(seed_file: str | Path | None, key_file: str | Path | None, root: Path | None = None):
    """The signing key (``key_file``, or the one beside the hidden seed's file), checked against the
    leaderboard's public key; returns its path and the key."""
    root = LEADERBOARD_DIR if root is None else root
    seed_path = hidden_seed_path(seed_file)
    if key_file is None and seed_path is None:
        raise ValueError(
            "verify signs its results: pass --signing-key FILE, or --hidden-seed-file with the key beside it."
        )
    path = Path(key_file) if key_file is not None else key_path_for(seed_path)
    key = load_signing_key(path)
    if public_key_bytes(key) != committed_public_key(root / "verify_key.pub"):
        raise ValueError(
            f"the signing key {path} is not the one registered in {root / 'verify_key.pub'}; use the leaderboard's key "
            "or register a new seed and key (football-bench leaderboard register-seed)."
        )
    return path.resolve(), key


def tied(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Two entries are tied when their Wilson 95 % intervals of Re overlap."""
    (lo_a, hi_a), (lo_b, hi_b) = a["metrics"]["Re_ci95"], b["metrics"]["Re_ci95"]
    return lo_a <= hi_b and lo_b <= hi_a


def ranked(
    task_id: str, verified: bool, root: Path | None = None, found: list[Entry] | None = None
) -> list[dict[str, Any]]:
    """Rows of one table, best Re first; ``rank`` is shared with the entry above when tied."""
    found = entries(root) if found is None else found
    docs = [e.doc for e in found if e.doc["task"]["id"] == task_id and e.verified == verified]
    docs.sort(key=lambda d: (-d["metrics"]["Re"], -d["metrics"]["R_r"]["mean"], d["agent"]["name"]))
    rows, rank = [], 0
    for i, doc in enumerate(docs):
        is_tied = i > 0 and tied(doc, docs[i - 1])
        rank = rank if is_tied else i + 1
        rows.append({"rank": rank, "tied": is_tied or (i + 1 < len(docs) and tied(doc, docs[i + 1])), "doc": doc})
    return rows


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f}"


_MARKDOWN_SPECIAL = re.compile(r"([\\`*_{}\[\]()#+!|~-])")


def _markdown(text: str) -> str:
    """Text as a Markdown table cell shows it: HTML entities and backslash-escaped punctuation."""
    return _MARKDOWN_SPECIAL.sub(r"\\\1", html.escape(" ".join(text.split())))


def _cells(row: dict[str, Any], text: Callable[[str], str] = str) -> list[str]:
    """A row's cells; ``text`` formats the submitter's own words (name, category) for the medium."""
    d = row["doc"]
    m, a = d["metrics"], d["agent"]
    lo, hi = m["Re_ci95"]
    samples = "—" if a["training_samples"] is None else f"{a['training_samples']:,}"
    badge = "✓ verified" if d["seed"]["kind"] == "hidden" else "self-reported"
    rank = f"{row['rank']}{' (tie)' if row['tied'] else ''}"
    return [
        rank,
        text(a["name"]),
        text(a["category"]),
        f"{_pct(m['Re'])} [{_pct(lo)}, {_pct(hi)}]",
        _other_aero(m),
        _pct(m["R_r"]["mean"]),
        _pct(m["R_r"]["worst"]),
        f"{m['t_a']:.4f}",
        samples,
        badge,
    ]


def _other_aero(m: dict[str, Any]) -> str:
    """Re under the other aerodynamic models, mean / worst (a result made before the models has none)."""
    other = m.get("Re_other_aero")
    return "—" if other is None else f"{_pct(other['mean'])} / {_pct(other['worst'])}"


HEADERS = [
    "rank",
    "agent",
    "category",
    "Re % [95 % CI]",
    "Re under the other models % (mean / worst)",
    "R_r mean %",
    "R_r worst %",
    "t_a [s/m]",
    "samples",
    "status",
]


def _tables(root: Path) -> Iterator[tuple[str, bool, list[dict[str, Any]]]]:
    """The non-empty tables: for each task, verified entries first, then self-reported ones."""
    found = entries(root, _report_refused)
    for task in TASKS.values():
        for verified in (True, False):
            rows = ranked(task.id, verified, root, found)
            if rows:
                yield task.id, verified, rows


def build_markdown(root: Path | None = None) -> str:
    root = LEADERBOARD_DIR if root is None else root
    lines = [
        "# football-bench leaderboard",
        "",
        "Generated by `football-bench leaderboard build` from `leaderboard/entries/`; do not edit by hand.",
        "Re: success rate over the 1,000 test states (Wilson 95 % interval). Entries whose intervals overlap are",
        "marked as tied and share a rank. Verified entries were evaluated on the hidden seed.",
    ]
    for task_id, verified, rows in _tables(root):
        lines += [
            "",
            f"## {task_id} — {'verified' if verified else 'self-reported'}",
            "",
            "| " + " | ".join(HEADERS) + " |",
            "|" + "---|" * len(HEADERS),
        ]
        lines += ["| " + " | ".join(_cells(r, _markdown)) + " |" for r in rows]
    return "\n".join(lines) + "\n"


_SORT_JS = """
document.querySelectorAll("table.board").forEach(function (table) {
  table.querySelectorAll("th").forEach(function (th, col) {
    th.addEventListener("click", function () {
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      var asc = th.getAttribute("data-order") !== "asc";
      table.querySelectorAll("th").forEach(function (h) { h.removeAttribute("data-order"); });
      th.setAttribute("data-order", asc ? "asc" : "desc");
      rows.sort(function (a, b) {
        var x = a.cells[col].getAttribute("data-value"), y = b.cells[col].getAttribute("data-value");
        var nx = parseFloat(x), ny = parseFloat(y);
        var c = (!isNaN(nx) && !isNaN(ny)) ? nx - ny : x.localeCompare(y);
        return asc ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""


def _sort_values(row: dict[str, Any]) -> list[str]:
    d = row["doc"]
    m, a = d["metrics"], d["agent"]
    return [
        str(row["rank"]),
        a["name"],
        a["category"],
        repr(m["Re"]),
        repr(m["Re_other_aero"]["mean"]) if "Re_other_aero" in m else "-1",
        repr(m["R_r"]["mean"]),
        repr(m["R_r"]["worst"]),
        repr(m["t_a"]),
        str(a["training_samples"] if a["training_samples"] is not None else -1),
        d["seed"]["kind"],
    ]


def build_site(root: Path | None = None, media: Path | None = None) -> str:
    root = LEADERBOARD_DIR if root is None else root
    media = REPO_ROOT / "docs" / "media" if media is None else media
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8"><title>football-bench leaderboard</title>',
        "<style>body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse;margin:1em 0}"
        "th,td{border:1px solid #ccc;padding:4px 8px;text-align:right}th{cursor:pointer;background:#eef}"
        "td:nth-child(2),td:nth-child(3){text-align:left}img{max-width:32em;margin:0.5em}</style></head><body>",
        "<h1>football-bench leaderboard</h1>",
        "<p>Generated from <code>leaderboard/entries/</code>. Click a column header to sort. Re: success rate over "
        "1,000 test states with its Wilson 95 % interval; overlapping intervals are marked as ties.</p>",
    ]
    for task_id, verified, rows in _tables(root):
        label = "verified" if verified else "self-reported"
        table_id = f"{get_task(task_id).name}-{'verified' if verified else 'self'}"
        parts.append(f"<h2>{html.escape(task_id)} — {label}</h2>")
        parts.append(
            f'<table class="board" id="{table_id}"><thead><tr>'
            + "".join(f"<th>{html.escape(h)}</th>" for h in HEADERS)
            + "</tr></thead><tbody>"
        )
        for row in rows:
            cells = zip(_cells(row), _sort_values(row), strict=True)
            parts.append(
                "<tr>" + "".join(f'<td data-value="{html.escape(v)}">{html.escape(c)}</td>' for c, v in cells) + "</tr>"
            )
        parts.append("</tbody></table>")
    images = sorted(p.name for p in media.glob("*.png")) if media.is_dir() else []
    if images:
        parts.append("<h2>Learning curves, landing plots and kicks</h2>")
        parts += [f'<img src="media/{html.escape(name)}" alt="{html.escape(name)}">' for name in images]
    parts += [f"<script>{_SORT_JS}</script>", "</body></html>"]
    return "\n".join(parts) + "\n"


def build(root: Path | None = None, media: Path | None = None) -> list[Path]:
    """Write ``README.md`` and ``site/index.html`` (with copies of the media it shows)."""
    root = LEADERBOARD_DIR if root is None else root
    media = REPO_ROOT / "docs" / "media" if media is None else media
    readme = root / "README.md"
    readme.write_text(build_markdown(root))
    site = root / "site"
    if (site / "media").exists():
        shutil.rmtree(site / "media")
    (site / "media").mkdir(parents=True)
    if media.is_dir():
        for image in sorted(media.glob("*.png")):
            shutil.copyfile(image, site / "media" / image.name)
    index = site / "index.html"
    index.write_text(build_site(root, media))
    return [readme, index]
