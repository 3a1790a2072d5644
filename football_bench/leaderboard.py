"""The leaderboard: entries (result files), their checks, verification on the hidden seed,
and the generated ``leaderboard/README.md`` and static site.

Entries live in ``leaderboard/entries/<task>/<agent>.<self|verified>.json``. A self-reported
entry is evaluated on the public seed; a verified one on the hidden seed, whose SHA-256
fingerprint alone is registered in ``leaderboard/hidden_seed.sha256``. Everything under
``leaderboard/README.md`` and ``leaderboard/site/`` is generated: building twice gives the
same bytes.
"""

from __future__ import annotations

import html
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from football_bench import BENCHMARK_VERSION
from football_bench.constants import REPO_ROOT
from football_bench.evaluation.protocol import PUBLIC
from football_bench.evaluation.results import read_result, write_result

LEADERBOARD_DIR = REPO_ROOT / "leaderboard"
TASK_IDS = ("Pass-v0", "Chip-v0")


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


def entries(root: Path | None = None) -> list[Entry]:
    root = LEADERBOARD_DIR if root is None else root
    return sorted((Entry(read_result(p), p) for p in (root / "entries").glob("*/*.json")), key=lambda e: e.key)


def submit(result_path: str | Path, root: Path | None = None) -> Path:
    """Check a result file and add it to the entries; returns the entry's path."""
    root = LEADERBOARD_DIR if root is None else root
    doc = read_result(result_path)  # schema and content hash: a tampered file stops here
    if doc["benchmark_version"] != BENCHMARK_VERSION:
        raise SubmitError(
            f"{result_path}: benchmark version {doc['benchmark_version']}; this leaderboard ranks version "
            f"{BENCHMARK_VERSION}. Re-evaluate with this football-bench."
        )
    seed = doc["seed"]
    if seed["kind"] == "public" and seed["fingerprint"] != PUBLIC.fingerprint:
        raise SubmitError(f"{result_path}: evaluated on seed {seed['value']}, not the public test seed {PUBLIC.value}.")
    if seed["kind"] == "hidden" and seed["fingerprint"] != registered_fingerprint(root):
        raise SubmitError(f"{result_path}: evaluated on a hidden seed that is not the leaderboard's.")
    entry = Entry(doc, Path())
    for other in entries(root):
        if other.doc["content_hash"] == doc["content_hash"] or other.key == entry.key:
            raise SubmitError(
                f"{result_path}: {entry.key[1]} already has a {entry.key[2]} entry for {entry.key[0]} "
                f"({other.path.name}); remove it first to replace it."
            )
    kind = "verified" if entry.verified else "self"
    target = root / "entries" / doc["task"]["id"].split("-")[0].lower() / f"{doc['agent']['name']}.{kind}.json"
    write_result(doc, target)
    return target


def tied(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Two entries are tied when their Wilson 95 % intervals of Re overlap."""
    (lo_a, hi_a), (lo_b, hi_b) = a["metrics"]["Re_ci95"], b["metrics"]["Re_ci95"]
    return lo_a <= hi_b and lo_b <= hi_a


def ranked(task_id: str, verified: bool, root: Path | None = None) -> list[dict[str, Any]]:
    """Rows of one table, best Re first; ``rank`` is shared with the entry above when tied."""
    root = LEADERBOARD_DIR if root is None else root
    docs = [e.doc for e in entries(root) if e.doc["task"]["id"] == task_id and e.verified == verified]
    docs.sort(key=lambda d: (-d["metrics"]["Re"], -d["metrics"]["R_r"]["mean"], d["agent"]["name"]))
    rows, rank = [], 0
    for i, doc in enumerate(docs):
        is_tied = i > 0 and tied(doc, docs[i - 1])
        rank = rank if is_tied else i + 1
        rows.append({"rank": rank, "tied": is_tied or (i + 1 < len(docs) and tied(doc, docs[i + 1])), "doc": doc})
    return rows


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f}"


def _cells(row: dict[str, Any]) -> list[str]:
    d = row["doc"]
    m, a = d["metrics"], d["agent"]
    lo, hi = m["Re_ci95"]
    samples = "—" if a["training_samples"] is None else f"{a['training_samples']:,}"
    badge = "✓ verified" if d["seed"]["kind"] == "hidden" else "self-reported"
    rank = f"{row['rank']}{' (tie)' if row['tied'] else ''}"
    return [
        rank,
        a["name"],
        a["category"],
        f"{_pct(m['Re'])} [{_pct(lo)}, {_pct(hi)}]",
        _pct(m["R_r"]["mean"]),
        _pct(m["R_r"]["worst"]),
        f"{m['t_a']:.4f}",
        samples,
        badge,
    ]


HEADERS = ["rank", "agent", "category", "Re % [95 % CI]", "R_r mean %", "R_r worst %", "t_a [s/m]", "samples", "status"]


def _tables(root: Path) -> Iterator[tuple[str, bool, list[dict[str, Any]]]]:
    """The non-empty tables: for each task, verified entries first, then self-reported ones."""
    for task_id in TASK_IDS:
        for verified in (True, False):
            rows = ranked(task_id, verified, root)
            if rows:
                yield task_id, verified, rows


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
        lines += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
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
        table_id = f"{task_id.split('-')[0].lower()}-{'verified' if verified else 'self'}"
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
