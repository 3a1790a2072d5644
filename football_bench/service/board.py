"""The live leaderboard: the service's entries ranked and rendered by
:mod:`football_bench.leaderboard`, the same code that builds the committed page.

Entries change only when a job finishes, so the rendered JSON and pages are kept in memory
and rebuilt when the entries' version (count, last id) moves.
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from football_bench import leaderboard as lb
from football_bench.constants import REPO_ROOT
from football_bench.service.jobs import board_version, latest_entries
from football_bench.service.models import Entry, Job
from football_bench.tasks import TASKS, get_task

log = logging.getLogger("football_bench.service")
MEDIA = REPO_ROOT / "docs" / "media"


@dataclass
class Snapshot:
    version: tuple[int, int] | None = None
    json: dict[str, bytes] = field(default_factory=dict)
    """Per short task name: the leaderboard document, encoded."""
    pages: dict[str | None, str] = field(default_factory=dict)
    """Per short task name, and ``None`` for all tasks: the HTML page."""


def write_entries(docs: list[dict[str, Any]], root: Path) -> list[Path]:
    """Lay ``docs`` out as leaderboard entries under ``root`` (``entries/<task>/<slug>.verified.json``)."""
    paths = []
    for doc in docs:
        task = get_task(doc["task"]["id"]).name
        path = root / "entries" / task / f"{lb.slug(doc['agent']['name'])}.verified.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
        paths.append(path)
    return paths


REGISTRY_FILES = ("hidden_seed.sha256", "verify_key.pub")
"""A leaderboard folder's public registry: what its verified entries are checked against."""


class Board:
    """The rendered leaderboard, refreshed by a thread of its own: a read never queries the
    database or waits for a rebuild, and sees a finished job's entry within ``refresh_s``."""

    def __init__(self, sessions: sessionmaker[Session], registry: Path, refresh_s: float = 0.5) -> None:
        self._sessions = sessions
        self._registry = registry
        self._refresh_s = refresh_s
        self._snapshot = Snapshot()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def current(self) -> Snapshot:
        return self._snapshot

    def refresh(self) -> None:
        """Rebuild when the entries changed since the last build."""
        with self._sessions() as session:
            version = board_version(session)
        if version != self._snapshot.version:
            self._snapshot = self._build()

    def start(self) -> None:
        self.refresh()
        self._thread = threading.Thread(target=self._run, name="leaderboard", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def _run(self) -> None:
        while not self._stop.wait(self._refresh_s):
            try:
                self.refresh()
            except Exception:  # the database away for a moment: keep serving the last snapshot
                log.exception("leaderboard: refresh failed; serving the previous one")

    def _build(self) -> Snapshot:
        with self._sessions() as session:
            version = board_version(session)
            entries = latest_entries(session)
            jobs = {job.id: job for job in session.scalars(select(Job).where(Job.id.in_({e.job_id for e in entries})))}
        snapshot = Snapshot(version)
        with tempfile.TemporaryDirectory(prefix="football-bench-board-") as scratch:
            for name, task in TASKS.items():
                task_id = task.id
                mine = [e for e in entries if e.task_id == task_id]
                root = self._root(Path(scratch) / name)
                write_entries([e.doc for e in mine], root)
                snapshot.json[name] = json.dumps(_document(task_id, root, mine, jobs)).encode()
                snapshot.pages[name] = lb.build_site(root, Path(scratch) / "no-media")
            all_tasks = self._root(Path(scratch) / "all")
            write_entries([e.doc for e in entries], all_tasks)
            snapshot.pages[None] = lb.build_site(all_tasks, MEDIA)
        return snapshot

    def _root(self, root: Path) -> Path:
        """A scratch leaderboard folder with the registry's files, for the leaderboard's own checks."""
        root.mkdir(parents=True)
        for name in REGISTRY_FILES:
            if (self._registry / name).is_file():
                shutil.copyfile(self._registry / name, root / name)
        return root


def _document(task_id: str, root: Path, entries: list[Entry], jobs: dict[str, Job]) -> dict[str, Any]:
    """The task's ranked learners and, apart and unranked, its model-based reference entries."""
    by_name = {e.name: e for e in entries}

    def row(doc: dict[str, Any]) -> dict[str, Any]:
        entry = by_name[doc["agent"]["name"]]
        metrics = doc["metrics"]
        return {
            "name": doc["agent"]["name"],
            "description": jobs[entry.job_id].description,
            "job_id": entry.job_id,
            "Re": metrics["Re"],
            "Re_ci95": metrics["Re_ci95"],
            "R_r_mean": metrics["R_r"]["mean"],
            "R_r_worst": metrics["R_r"]["worst"],
            "t_a": metrics["t_a"],
            "doc": doc,
        }

    found = lb.entries(root)  # read and checked once for both lists
    ranked = [{"rank": r["rank"], "tied": r["tied"], **row(r["doc"])} for r in lb.ranked(task_id, True, root, found)]
    references = [row(e.doc) for e in lb.references(task_id, found) if e.verified]
    return {"task": task_id, "entries": ranked, "references": references}
