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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import quote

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
from football_bench.provenance import Provenance, Provenances, TrainingRun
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


REFERENCE_CATEGORY = "model-based"
"""Agents of this category search the simulator itself (the planners): a ceiling that learners are
measured against, shown as a reference line and never ranked among them."""


def is_reference(doc: dict[str, Any]) -> bool:
    return doc["agent"]["category"] == REFERENCE_CATEGORY


def ranked(
    task_id: str, verified: bool, root: Path | None = None, found: list[Entry] | None = None
) -> list[dict[str, Any]]:
    """Rows of one table, best Re first; ``rank`` is shared with the entry above when tied. The
    model-based references are left out (:func:`references`)."""
    found = entries(root) if found is None else found
    mine = [e for e in found if e.doc["task"]["id"] == task_id and e.verified == verified and not is_reference(e.doc)]
    mine.sort(key=lambda e: (-e.doc["metrics"]["Re"], -e.doc["metrics"]["R_r"]["mean"], e.doc["agent"]["name"]))
    docs = [e.doc for e in mine]
    rows, rank = [], 0
    for i, (entry, doc) in enumerate(zip(mine, docs, strict=True)):
        is_tied = i > 0 and tied(doc, docs[i - 1])
        rank = rank if is_tied else i + 1
        is_tied = is_tied or (i + 1 < len(docs) and tied(doc, docs[i + 1]))
        rows.append({"rank": rank, "tied": is_tied, "doc": doc, "path": entry.path})
    return rows


def references(task_id: str, found: list[Entry]) -> list[Entry]:
    """The task's model-based entries, verified ones first, best Re first."""
    mine = [e for e in found if e.doc["task"]["id"] == task_id and is_reference(e.doc)]
    return sorted(mine, key=lambda e: (not e.verified, -e.doc["metrics"]["Re"], e.doc["agent"]["name"]))


# The page: rows are cut into columns of pieces, which each medium (Markdown, HTML) renders and escapes.


@dataclass(frozen=True)
class Words:
    """Text taken from an entry or a run's files (names, categories, machines): data, escaped wherever shown."""

    text: str


@dataclass(frozen=True)
class Link:
    """A file of the repository, by its repository-relative path (derived, and checked to exist)."""

    text: str
    path: str


Piece = str | Words | Link
"""A part of a cell; a plain ``str`` is the page's own wording and figures."""


@dataclass(frozen=True)
class Row:
    rank: int
    tied: bool
    doc: dict[str, Any]
    prov: Provenance


@dataclass(frozen=True)
class Column:
    """A column of the ranked tables: its header, its cell, and the value it sorts by in the page."""

    header: str
    cell: Callable[[Row], list[Piece]]
    sort: Callable[[Row], str]
    align: str = "num"
    """How the page sets it: ``"num"`` (figures: right, unbroken), ``"word"`` (left, unbroken) or
    ``"text"`` (left, wrapped)."""


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f}"


def _other_aero(m: dict[str, Any]) -> str:
    """Re under the other aerodynamic models, mean / worst (a result made before the models has none)."""
    other = m.get("Re_other_aero")
    return "—" if other is None else f"{_pct(other['mean'])} / {_pct(other['worst'])}"


def _re(m: dict[str, Any]) -> str:
    lo, hi = m["Re_ci95"]
    return f"{_pct(m['Re'])} [{_pct(lo)}, {_pct(hi)}]"


ISOLATION = {
    "sandbox": "sandbox (bubblewrap)",
    "process": "own process, no sandbox",
    "none": "none (evaluator's process)",
}


def _status(doc: dict[str, Any]) -> list[Piece]:
    if doc["seed"]["kind"] == "hidden":  # only entries whose signature checks are shown
        return ["✓ verified, signed"]
    return ["self-reported, unsigned"]


def _files(p: Provenance) -> list[Piece]:
    links = [
        Link(text, path)
        for text, path in (
            ("agent", p.agent_file),
            ("weights", p.weights),
            ("config", p.run and p.run.config),
        )
        if path is not None
    ]
    pieces: list[Piece] = [piece for i, link in enumerate(links) for piece in ([" · "] if i else []) + [link]]
    if p.agent_changed:
        pieces.insert(1, " (changed since the entry)")
    return pieces or ["—"]


def _seeds(run: TrainingRun | None) -> str:
    if run is None or run.seed is None:
        return "—"
    return f"{run.seed} of {', '.join(map(str, run.seeds))}" if len(run.seeds) > 1 else str(run.seed)


def _budget(run: TrainingRun | None) -> str:
    if run is None or run.total_samples is None:
        return "—"
    limit = f"{run.total_samples:,} states" + (f" or {run.time_budget_s / 60:.0f} min" if run.time_budget_s else "")
    if run.samples is None or run.wall_time_s is None:
        return limit
    return f"{limit}; used {run.samples:,} in {run.wall_time_s / 60:.1f} min"


def _training_hardware(run: TrainingRun | None) -> list[Piece]:
    if run is None or run.hardware is None:
        return ["—"]
    cpu = f"; {run.cpu_time_s / 60:.0f} CPU-min" if run.cpu_time_s is not None else ""
    return [Words(run.hardware), cpu]


def _number_or_minus(x: float | None) -> str:
    return "-1" if x is None else repr(x)


COLUMNS = [
    Column("rank", lambda r: [f"{r.rank}{' (tie)' if r.tied else ''}"], lambda r: str(r.rank)),
    Column("agent", lambda r: [Words(r.doc["agent"]["name"])], lambda r: r.doc["agent"]["name"], align="word"),
    Column(
        "category", lambda r: [Words(r.doc["agent"]["category"])], lambda r: r.doc["agent"]["category"], align="word"
    ),
    Column("Re % [95 % CI]", lambda r: [_re(r.doc["metrics"])], lambda r: repr(r.doc["metrics"]["Re"])),
    Column(
        "Re under the other models % (mean / worst)",
        lambda r: [_other_aero(r.doc["metrics"])],
        lambda r: _number_or_minus(r.doc["metrics"].get("Re_other_aero", {}).get("mean")),
    ),
    Column(
        "R_r mean %", lambda r: [_pct(r.doc["metrics"]["R_r"]["mean"])], lambda r: repr(r.doc["metrics"]["R_r"]["mean"])
    ),
    Column(
        "R_r worst %",
        lambda r: [_pct(r.doc["metrics"]["R_r"]["worst"])],
        lambda r: repr(r.doc["metrics"]["R_r"]["worst"]),
    ),
    Column("t_a [s/m]", lambda r: [f"{r.doc['metrics']['t_a']:.4f}"], lambda r: repr(r.doc["metrics"]["t_a"])),
    Column(
        "samples",
        lambda r: ["—" if r.doc["agent"]["training_samples"] is None else f"{r.doc['agent']['training_samples']:,}"],
        lambda r: _number_or_minus(r.doc["agent"]["training_samples"]),
    ),
    Column("status", lambda r: _status(r.doc), lambda r: r.doc["seed"]["kind"], align="text"),
    Column(
        "isolation",
        lambda r: [ISOLATION.get(r.doc.get("isolation", ""), "unrecorded")],
        lambda r: str(r.doc.get("isolation", "")),
        align="text",
    ),
    Column(
        "date", lambda r: [Words(r.doc["run"]["created_utc"][:10])], lambda r: r.doc["run"]["created_utc"], align="word"
    ),
    Column("commit", lambda r: [r.prov.commit or "—"], lambda r: r.prov.commit or "", align="word"),
    Column("seeds", lambda r: [_seeds(r.prov.run)], lambda r: _seeds(r.prov.run), align="text"),
    Column(
        "training budget",
        lambda r: [_budget(r.prov.run)],
        lambda r: _number_or_minus(r.prov.run and r.prov.run.total_samples),
        align="text",
    ),
    Column(
        "hardware",
        lambda r: _training_hardware(r.prov.run),
        lambda r: (r.prov.run and r.prov.run.hardware) or "",
        align="text",
    ),
    Column("files", lambda r: _files(r.prov), lambda r: r.prov.agent_file or "", align="text"),
]
"""The ranked tables' columns, in order; a new column is one more ``Column``."""
HEADERS = [c.header for c in COLUMNS]

REFERENCE_HEADERS = ["reference", "Re % [95 % CI]", "R_r mean %", "R_r worst %", "t_a [s/m]", "source"]
PAPER_SOURCE = "the paper's reported figures (SPEC §7)"


@dataclass(frozen=True)
class Reference:
    """A reference line: a model-based entry or one of the paper's figures; shown, never ranked."""

    label: list[Piece]
    re: float
    cells: list[list[Piece]]
    """The cells after the label, as :data:`REFERENCE_HEADERS` names them."""


def _references(task: Task, found: list[Entry], provs: Provenances) -> list[Reference]:
    out = []
    for e in references(task.id, found):
        m = e.doc["metrics"]
        out.append(
            Reference(
                [
                    Words(e.doc["agent"]["name"]),
                    f" (model-based ceiling, {'verified' if e.verified else 'self-reported'})",
                ],
                m["Re"],
                [
                    [_re(m)],
                    [_pct(m["R_r"]["mean"])],
                    [_pct(m["R_r"]["worst"])],
                    [f"{m['t_a']:.4f}"],
                    [*_status(e.doc), "; ", *_files(provs.of(e.doc, e.path))],
                ],
            )
        )
    for algorithm, fig in (task.paper or {}).items():
        t_a = "—" if fig["t_a"] is None else f"{fig['t_a']:.4f}"
        cells = [[_pct(fig["Re"])], [_pct(fig["R_r"])], ["—"], [t_a], [PAPER_SOURCE]]
        out.append(Reference([f"paper: {algorithm}"], fig["Re"], cells))
    return out


@dataclass(frozen=True)
class TaskBoard:
    """What the page shows of one task: its ranked tables (verified first) and its reference lines."""

    task: Task
    tables: list[tuple[bool, list[Row]]]
    references: list[Reference]


def boards(root: Path | None = None) -> list[TaskBoard]:
    """The tasks that have entries, each with its non-empty ranked tables and its references."""
    found = entries(LEADERBOARD_DIR if root is None else root, _report_refused)
    provs = Provenances()
    boards = []
    for task in TASKS.values():
        if not any(e.doc["task"]["id"] == task.id for e in found):
            continue
        tables = []
        for verified in (True, False):
            rows = [
                Row(r["rank"], r["tied"], r["doc"], provs.of(r["doc"], r["path"]))
                for r in ranked(task.id, verified, root, found)
            ]
            if rows:
                tables.append((verified, rows))
        boards.append(TaskBoard(task, tables, _references(task, found, provs)))
    return boards


def _repo_prefix(folder: Path) -> str | None:
    """The relative link from ``folder`` to the repository's root, or None for a folder outside it."""
    if not folder.resolve().is_relative_to(REPO_ROOT.resolve()):
        return None
    return Path(os.path.relpath(REPO_ROOT.resolve(), folder.resolve())).as_posix() + "/"


_MARKDOWN_SPECIAL = re.compile(r"([\\`*_{}\[\]()#+!|~-])")


def _markdown(text: str) -> str:
    """Text as a Markdown table cell shows it: HTML entities and backslash-escaped punctuation."""
    return _MARKDOWN_SPECIAL.sub(r"\\\1", html.escape(" ".join(text.split())))


def _md_cell(pieces: list[Piece], prefix: str | None) -> str:
    out = []
    for p in pieces:
        if isinstance(p, Link):
            out.append(f"[{_markdown(p.text)}]({prefix}{quote(p.path)})" if prefix else _markdown(p.path))
        else:
            out.append(_markdown(p.text) if isinstance(p, Words) else p)
    return "".join(out)


def _html_cell(pieces: list[Piece], prefix: str | None) -> str:
    out = []
    for p in pieces:
        if isinstance(p, Link):
            out.append(
                f'<a href="{html.escape(prefix + quote(p.path))}">{html.escape(p.text)}</a>'
                if prefix
                else f"<code>{html.escape(p.path)}</code>"
            )
        else:
            out.append(html.escape(p.text if isinstance(p, Words) else p))
    return "".join(out)


def _kind(verified: bool) -> str:
    return "verified" if verified else "self-reported"


LEGEND = [
    "Re: success rate over the 1,000 test states (Wilson 95 % interval). Entries whose intervals overlap are",
    "marked as tied and share a rank. Verified entries were evaluated on the hidden seed, in the verifier's",
    "sandbox, and signed by the key of `leaderboard/verify_key.pub`; self-reported ones on the public seed.",
    "The model-based planners (they search the simulator itself) and the paper's figures are reference",
    "lines, not ranked. Seeds, budget and hardware are those of the training run behind the weights",
    "(`results/reproduce-full/runs`); commit: the one that added the entry.",
]


def build_markdown(root: Path | None = None, shown: list[TaskBoard] | None = None) -> str:
    """``README.md`` of the leaderboard folder ``root`` (``shown``: its :func:`boards`, when already made)."""
    root = LEADERBOARD_DIR if root is None else root
    prefix = _repo_prefix(root)
    lines = [
        "# football-bench leaderboard",
        "",
        "Generated by `football-bench leaderboard build` from `leaderboard/entries/`; do not edit by hand.",
        *LEGEND,
    ]
    for board in boards(root) if shown is None else shown:
        for verified, rows in board.tables:
            lines += ["", f"## {board.task.id} — {_kind(verified)}", "", "| " + " | ".join(HEADERS) + " |"]
            lines.append("|" + "---|" * len(HEADERS))
            lines += ["| " + " | ".join(_md_cell(c.cell(r), prefix) for c in COLUMNS) + " |" for r in rows]
        if board.references:
            lines += ["", f"## {board.task.id} — reference lines (not ranked)", ""]
            lines += ["| " + " | ".join(REFERENCE_HEADERS) + " |", "|" + "---|" * len(REFERENCE_HEADERS)]
            lines += [
                "| " + " | ".join(_md_cell(c, prefix) for c in [ref.label, *ref.cells]) + " |"
                for ref in board.references
            ]
    return "\n".join(lines) + "\n"


_PAGE_JS = """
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
var tabs = Array.prototype.slice.call(document.querySelectorAll("nav.tasks button"));
function showTask(name) {
  tabs.forEach(function (b) { b.setAttribute("aria-selected", String(b.getAttribute("data-task") === name)); });
  document.querySelectorAll("section.task").forEach(function (s) { s.hidden = s.getAttribute("data-task") !== name; });
}
tabs.forEach(function (b) {
  b.addEventListener("click", function () { showTask(b.getAttribute("data-task")); });
});
var asked = location.hash.slice(1);
if (tabs.length) {
  var known = tabs.some(function (b) { return b.getAttribute("data-task") === asked; });
  showTask(known ? asked : tabs[0].getAttribute("data-task"));
}
"""

_CSS = (
    "body{font-family:system-ui,sans-serif;line-height:1.4;color:#1b1b1b;margin:0 auto;padding:1em;max-width:96em}"
    "h1{font-size:1.6em;margin:.3em 0}h2{margin:1em 0 .3em}h3{margin:1.2em 0 .3em;font-size:1.05em}"
    "p{max-width:60em}code{font-size:.9em}"
    "nav.tasks{display:flex;flex-wrap:wrap;gap:.5em;position:sticky;top:0;background:#fff;padding:.6em 0;z-index:1}"
    "nav.tasks button{font:inherit;padding:.35em 1.1em;border:1px solid #557;border-radius:1.2em;background:#fff;"
    "cursor:pointer}nav.tasks button[aria-selected=true]{background:#335;color:#fff}"
    ".scroll{overflow-x:auto}table{border-collapse:collapse;margin:.3em 0 1em;font-size:.85em}"
    "th,td{border:1px solid #ccc;padding:3px 6px;text-align:right;vertical-align:top}th{background:#eef}"
    "table.board th{cursor:pointer}.word,.text{text-align:left}td.num,td.word{white-space:nowrap}"
    "figure{margin:.8em 0}figcaption{font-size:.9em;color:#333;max-width:52em}"
    ".chart>svg{width:100%;max-width:36em;height:auto;font-size:12px}"
    ".legend{list-style:none;padding:0;margin:.2em 0;font-size:.9em}.legend li{margin:.1em 0}"
    ".bar{fill:#5b8cc8}.ci{stroke:#1b1b1b;stroke-width:1.5}.grid{stroke:#ddd}.axis{stroke:#555}"
    ".figures{display:grid;grid-template-columns:repeat(auto-fill,minmax(min(100%,34em),1fr));gap:1em}"
    ".figures img{width:100%;height:auto;border:1px solid #eee}"
    '.figures figure:has(img[src$="_reliability.png"]){grid-column:1/-1}'  # a row of panels: the whole width
    "@media (max-width:760px){body{padding:.6em}table,tbody,tr,td{display:block}thead{display:none}"
    "table{font-size:.9em}tr{border:1px solid #bbb;border-radius:6px;margin:0 0 .8em;padding:.2em .5em}"
    "td,td.word,td.text{border:0;border-bottom:1px solid #eee;display:flex;justify-content:space-between;gap:1em;"
    "text-align:right;overflow-wrap:anywhere}"
    "td:last-child{border-bottom:0}td.num,td.word{white-space:normal}"
    "td::before{content:attr(data-label);font-weight:600;text-align:left;flex:none;"
    "max-width:45%}}"
)
REFERENCE_COLOURS = ("#c0392b", "#7d3c98", "#1e8449", "#b9770e", "#566573")


def _svg_text(x: float, y: float, text: str, anchor: str = "start", extra: str = "") -> str:
    return f'<text x="{x:.1f}" y="{y:.1f}" text-anchor="{anchor}"{extra}>{html.escape(text)}</text>'


def _plain(pieces: list[Piece]) -> str:
    return "".join(p if isinstance(p, str) else p.text for p in pieces)


def _chart(board: TaskBoard) -> str:
    """Re of the first table's entries (bars with their Wilson intervals) against the task's reference
    lines, as inline SVG with labelled axes, an HTML legend (it wraps on a phone) and a caption."""
    verified, rows = board.tables[0] if board.tables else (True, [])
    width, left, right, top, step, bar = 420, 104, 14, 8, 22, 14
    plot = width - left - right
    bottom = top + max(len(rows), 1) * step

    def x(v: float) -> float:
        return left + plot * v

    parts = []
    for tick in range(0, 101, 20):
        parts.append(f'<line class="grid" x1="{x(tick / 100):.1f}" y1="{top}" x2="{x(tick / 100):.1f}" y2="{bottom}"/>')
        parts.append(_svg_text(x(tick / 100), bottom + 15, str(tick), "middle"))
    for i, row in enumerate(rows):
        y = top + i * step + (step - bar) / 2
        name, m = row.doc["agent"]["name"], row.doc["metrics"]
        short = name if len(name) <= 13 else name[:12] + "…"
        lo, hi = m["Re_ci95"]
        parts += [
            f'<text x="{left - 5}" y="{y + bar - 3:.1f}" text-anchor="end"><title>{html.escape(name)}</title>'
            f"{html.escape(short)}</text>",
            f'<rect class="bar" x="{left}" y="{y:.1f}" width="{plot * m["Re"]:.1f}" height="{bar}"/>',
            f'<line class="ci" x1="{x(lo):.1f}" y1="{y + bar / 2:.1f}" x2="{x(hi):.1f}" y2="{y + bar / 2:.1f}"/>',
        ]
    parts.append(f'<line class="axis" x1="{left}" y1="{bottom}" x2="{left + plot}" y2="{bottom}"/>')
    parts.append(f'<line class="axis" x1="{left}" y1="{top}" x2="{left}" y2="{bottom}"/>')
    parts.append(_svg_text(left + plot / 2, bottom + 31, "Re on the 1,000 test states [%]", "middle"))
    middle = (top + bottom) / 2
    parts.append(_svg_text(10, middle, "agent", "middle", f' transform="rotate(-90 10 {middle:.1f})"'))
    legend = []
    for j, ref in enumerate(board.references):
        colour, dash = REFERENCE_COLOURS[j % len(REFERENCE_COLOURS)], "6 3" if j % 2 == 0 else "2 3"
        style = f'stroke="{colour}" stroke-width="2" stroke-dasharray="{dash}"'
        parts.append(f'<line x1="{x(ref.re):.1f}" y1="{top - 4}" x2="{x(ref.re):.1f}" y2="{bottom}" {style}/>')
        legend.append(
            f'<li><svg width="28" height="8" aria-hidden="true"><line x1="0" y1="4" x2="28" y2="4" {style}/></svg> '
            f"{html.escape(_plain(ref.label))}: Re {_pct(ref.re)} %</li>"
        )
    caption = (
        f"Re of the {_kind(verified)} {board.task.id} entries, best first: bars with their Wilson 95 % intervals; "
        "the vertical lines are the reference lines (model-based ceiling and the paper's figures), not ranked."
    )
    return (
        f'<figure class="chart"><svg viewBox="0 0 {width} {bottom + 38}" role="img" '
        f'aria-label="Re of the {board.task.name} entries">{"".join(parts)}</svg>'
        f'<ul class="legend">{"".join(legend)}</ul><figcaption>{html.escape(caption)}</figcaption></figure>'
    )


FIGURES = (
    (
        r"reproduce_full_(?P<task>[a-z0-9]+)",
        "Validation Re against training states of every algorithm of the full reproduction on {task}, over its "
        "training seeds (line and band); the dashed line is the model-based ceiling.",
    ),
    (
        r"(?P<agent>[a-z0-9]+)_(?P<task>[a-z0-9]+)_curve",
        "Learning curve of {agent} on {task}: validation Re (left axis) and mean reward (right axis) against the "
        "training states.",
    ),
    (
        r"(?P<agent>[a-z0-9]+)_(?P<task>[a-z0-9]+)_landing",
        "Where the 1,000 test kicks of {agent} on {task} ended against the target: successes green, misses red.",
    ),
    (
        r"(?P<agent>[a-z0-9]+)_(?P<task>[a-z0-9]+)_reliability",
        "Reliability of {agent} on {task}: where the 200 flights of the one kick of each reliability state ended, "
        "with the state's success rate.",
    ),
    (
        r"(?P<agent>[a-z0-9]+)_(?P<task>[a-z0-9]+)_diagnosis(?P<spinless>_spinless)?",
        "Diagnosis of {agent} on {task}{spinless}: reward, critic and success on the way from the actor's kick to the "
        "reward-maximizing planner's (left), and each kick under an action error (right).",
    ),
    (
        r"(?P<task>[a-z0-9]+)_(?P<agent>[a-z0-9]+)_montage",
        "Rendered test kicks of {agent} on {task}, with each kick's outcome.",
    ),
)
"""The pictures of ``docs/media`` the page shows, by file name, with their captions."""
SCREENSHOTS = ("leaderboard_desktop.png", "leaderboard_phone.png")
"""The page itself as the browser test sees it (``tests/test_leaderboard.py``), kept in ``docs/media``."""
NOT_ON_THE_PAGE = (r"reproduce_full_[a-z0-9]+(-[a-z0-9]+)+_[a-z]+", r"aero-validation")
"""Pictures of ``docs/media`` that belong to no one task's section: the statistics over several tasks
(docs/results.md) and the ball models against measured kicks (docs/physics.md)."""


def _figures(media: Path) -> dict[str, list[tuple[str, str]]]:
    """``media``'s PNG files with a caption, by short task name: (file name, caption). A file that no
    pattern of :data:`FIGURES` names is left out, and said so; the page's own screenshots
    (:data:`SCREENSHOTS`) and the pictures of no one task (:data:`NOT_ON_THE_PAGE`) are left out silently."""
    found: dict[str, list[tuple[str, str]]] = {}
    for path in sorted(media.glob("*.png")) if media.is_dir() else []:
        if path.name in SCREENSHOTS or any(re.fullmatch(p, path.stem) for p in NOT_ON_THE_PAGE):
            continue
        for pattern, caption in FIGURES:
            m = re.fullmatch(pattern, path.stem)
            if m and m["task"] in TASKS:
                words = m.groupdict(default="")
                words["task"] = TASKS[m["task"]].id
                words["spinless"] = " (spinless kicks)" if words.get("spinless") else ""
                found.setdefault(m["task"], []).append((path.name, caption.format(**words)))
                break
        else:
            print(f"leaderboard: {path.name} has no caption (leaderboard.FIGURES); not shown", file=sys.stderr)
    return found


def _html_table(table_id: str, klass: str, headers: list[str], rows: list[list[tuple[str, str | None, str]]]) -> str:
    """A table; each cell is (its HTML, its sort value or None, its alignment as ``Column.align`` says)."""
    aligns = [align for _, _, align in rows[0]] if rows else ["num"] * len(headers)
    head = "".join(f'<th class="{a}">{html.escape(h)}</th>' for a, h in zip(aligns, headers, strict=True))
    body = []
    for row in rows:
        cells = []
        for header, (inner, value, align) in zip(headers, row, strict=True):
            attrs = f' data-label="{html.escape(header)}" class="{align}"'
            attrs += "" if value is None else f' data-value="{html.escape(value)}"'
            cells.append(f"<td{attrs}><span>{inner}</span></td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (
        f'<div class="scroll"><table class="{klass}" id="{table_id}"><thead><tr>{head}</tr></thead><tbody>'
        + "".join(body)
        + "</tbody></table></div>"
    )


def _section(board: TaskBoard, figures: list[tuple[str, str]], prefix: str | None) -> str:
    name = board.task.name
    parts = [f'<section class="task" id="task-{name}" data-task="{name}">', f"<h2>{html.escape(board.task.id)}</h2>"]
    if board.tables:
        parts.append(_chart(board))
    for verified, rows in board.tables:
        parts.append(f"<h3>{board.task.id} — {_kind(verified)}</h3>")
        cells = [[(_html_cell(c.cell(r), prefix), c.sort(r), c.align) for c in COLUMNS] for r in rows]
        parts.append(_html_table(f"{name}-{'verified' if verified else 'self'}", "board", HEADERS, cells))
    if board.references:
        parts.append(f"<h3>{board.task.id} — reference lines (not ranked)</h3>")
        cells = [
            [(_html_cell(c, prefix), None, "text" if i in (0, 5) else "num") for i, c in enumerate([r.label, *r.cells])]
            for r in board.references
        ]
        parts.append(_html_table(f"{name}-reference", "reference", REFERENCE_HEADERS, cells))
    if figures:
        parts.append(f"<h3>{board.task.id} — figures</h3>")
        parts.append('<div class="figures">')
        parts += [
            f'<figure><img src="media/{html.escape(file)}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            for file, caption in figures
        ]
        parts.append("</div>")
    parts.append("</section>")
    return "\n".join(parts)


def _code(text: str) -> str:
    """The page's own Markdown-ish text as HTML: `code` spans become code elements."""
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(text))


def build_site(
    root: Path | None = None,
    media: Path | None = None,
    shown: list[TaskBoard] | None = None,
    figures: dict[str, list[tuple[str, str]]] | None = None,
) -> str:
    """``site/index.html`` of the leaderboard folder ``root`` with the figures of ``media`` (``shown``,
    ``figures``: its :func:`boards` and :func:`_figures`, when already made)."""
    root = LEADERBOARD_DIR if root is None else root
    media = REPO_ROOT / "docs" / "media" if media is None else media
    shown = boards(root) if shown is None else shown
    figures = _figures(media) if figures is None else figures
    prefix = _repo_prefix(root / "site")
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>football-bench leaderboard</title><style>{_CSS}</style></head><body>",
        "<h1>football-bench leaderboard</h1>",
        f"<p>Generated from <code>leaderboard/entries/</code>. {_code(' '.join(LEGEND))} Click a column header "
        "to sort; pick the task above its tables.</p>",
        '<nav class="tasks" aria-label="task">'
        + "".join(
            f'<button type="button" data-task="{b.task.name}" aria-selected="false">{html.escape(b.task.id)}</button>'
            for b in shown
        )
        + "</nav>",
    ]
    parts += [_section(b, figures.get(b.task.name, []), prefix) for b in shown]
    parts += [f"<script>{_PAGE_JS}</script>", "</body></html>"]
    return "\n".join(parts) + "\n"


def build(root: Path | None = None, media: Path | None = None) -> list[Path]:
    """Write ``README.md`` and ``site/index.html`` (with copies of the media it shows)."""
    root = LEADERBOARD_DIR if root is None else root
    media = REPO_ROOT / "docs" / "media" if media is None else media
    shown = boards(root)
    readme = root / "README.md"
    readme.write_text(build_markdown(root, shown))
    site = root / "site"
    if (site / "media").exists():
        shutil.rmtree(site / "media")
    (site / "media").mkdir(parents=True)
    figures = _figures(media)
    for task_figures in figures.values():
        for file, _ in task_figures:
            shutil.copyfile(media / file, site / "media" / file)
    index = site / "index.html"
    index.write_text(build_site(root, media, shown, figures))
    return [readme, index]
