"""Where a leaderboard entry comes from, derived from the repository rather than written into the
entry (entries are content-hashed, verified ones signed): its agent file, the weights and the
training run behind them, and the commit that added the entry.

- The agent file is the one the entry names, when it lies in the repository's ``agents/`` (marked as changed
  when its SHA-256 is no longer the entry's ``agent.sha256``).
- The weights are ``agents/weights/<agent file's stem>.pt``, the reference agents' layout.
- The training run is the one under ``results/reproduce-full/runs`` whose own evaluation names
  those weights by their SHA-256 (a run evaluates its ``policy.pt``, which the weights are a copy
  of); its ``config.json``, ``summary.json``, ``resources.json`` and evaluation give the seed, the
  budget and the hardware, and the runs whose configs differ from it only in the seed give the
  seeds trained (:func:`_siblings`).
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path
from typing import Any

from football_bench.constants import REPO_ROOT

RUNS = Path("results") / "reproduce-full" / "runs"
AGENTS = Path("agents")
WEIGHTS = AGENTS / "weights"


@dataclass(frozen=True)
class TrainingRun:
    """A training run's folder (relative to the repository) and what its files say."""

    folder: str
    seed: int | None
    seeds: tuple[int, ...]
    """The seeds of the runs with the same config apart from the seed, this one's included."""
    total_samples: int | None
    time_budget_s: float | None
    samples: int | None
    wall_time_s: float | None
    cpu_time_s: float | None
    hardware: str | None

    @property
    def config(self) -> str:
        return f"{self.folder}/config.json"


@dataclass(frozen=True)
class Provenance:
    agent_file: str | None
    """Repository-relative, or None when the entry's file is not in the repository."""
    agent_changed: bool
    """The agent file differs from the one evaluated (its SHA-256 is not the entry's)."""
    weights: str | None
    run: TrainingRun | None
    commit: str | None
    """The commit that added the entry's file (None outside a git checkout, or not yet committed)."""


def _json(path: Path) -> dict[str, Any]:
    """A run's JSON file as a dict; a missing or broken file counts as empty."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return doc if isinstance(doc, dict) else {}


def _number(doc: dict[str, Any], key: str, kind: type) -> Any:
    value = doc.get(key)
    return kind(value) if isinstance(value, int | float) and not isinstance(value, bool) else None


def _hardware(run: dict[str, Any]) -> str | None:
    cpu, count = run.get("cpu"), run.get("cpu_count")
    if not isinstance(cpu, str):
        return None
    return f"{cpu}, {count} CPUs" if isinstance(count, int) else cpu


_SEED_SUFFIX = re.compile(r"-seed\d+$")


def _siblings(a: Path, b: Path, configs: dict[Path, dict[str, Any]]) -> bool:
    """Two runs of one setting on other seeds: their folders' names differ only in the ``-seed<N>``
    ending and their configs in the seed (a key that only one of them records was added later, with
    the older behaviour as its default)."""
    if _SEED_SUFFIX.sub("", a.name) != _SEED_SUFFIX.sub("", b.name):
        return False
    ca, cb = configs[a], configs[b]
    return all(ca[k] == cb[k] for k in (ca.keys() & cb.keys()) - {"seed"})


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@cache
def _runs(repo: Path) -> dict[str, TrainingRun]:
    """The reproduction's runs by the SHA-256 of the policy their evaluation names."""
    folders = sorted(p for p in (repo / RUNS).glob("*") if (p / "config.json").is_file())
    configs = {p: _json(p / "config.json") for p in folders}
    by_sha = {}
    for folder, config in configs.items():
        result = _json(folder / "result.json")
        sha = (result.get("agent") or {}).get("sha256")
        if not isinstance(sha, str):
            continue
        seeds = sorted(
            c["seed"]
            for other, c in configs.items()
            if isinstance(c.get("seed"), int) and _siblings(folder, other, configs)
        )
        summary = _json(folder / "summary.json")
        by_sha[sha] = TrainingRun(
            folder=folder.relative_to(repo).as_posix(),
            seed=_number(config, "seed", int),
            seeds=tuple(seeds),
            total_samples=_number(config, "total_samples", int),
            time_budget_s=_number(config, "time_budget_s", float),
            samples=_number(summary, "samples", int),
            wall_time_s=_number(summary, "wall_time_s", float),
            cpu_time_s=_number(_json(folder / "resources.json"), "cpu_time_s", float),
            hardware=_hardware(result.get("run") or {}),
        )
    return by_sha


def _added_in(repo: Path) -> dict[str, str]:
    """Repository-relative path -> short hash of the commit that added it to this branch's line (a merge
    when it came from another branch), for the leaderboard's files."""
    try:
        log = subprocess.run(
            [
                *("git", "-C", str(repo), "log", "--first-parent", "--diff-merges=first-parent", "--diff-filter=A"),
                *("--format=@%h", "--name-only", "--", "leaderboard"),
            ],
            capture_output=True,
            text=True,
            timeout=30,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return {}
    added, commit = {}, ""
    for line in log.splitlines():
        if line.startswith("@"):
            commit = line[1:]
        elif line:
            added.setdefault(line, commit)  # newest first: the last addition wins when a file was re-added
    return added


def _in_repo(repo: Path, name: object, folder: Path, suffix: str) -> Path | None:
    """``name`` as a ``suffix`` file under the repository's ``folder``, or None (absolute, escaping,
    elsewhere or missing paths included): an entry's words never make the page link anywhere else."""
    if not isinstance(name, str) or not name or Path(name).is_absolute():
        return None
    path = (repo / name).resolve()
    inside = path.is_relative_to(repo / folder) and path.suffix == suffix
    return path if inside and path.is_file() else None


class Provenances:
    """Provenance of the entries of one build; the runs and the git history are read once, when first needed."""

    def __init__(self, repo: Path = REPO_ROOT) -> None:
        self.repo = repo.resolve()

    @cached_property
    def _added(self) -> dict[str, str]:
        return _added_in(self.repo)

    def of(self, doc: dict[str, Any], entry_path: Path) -> Provenance:
        agent = doc["agent"]
        path = _in_repo(self.repo, agent.get("file"), AGENTS, ".py")
        changed = path is not None and _sha256(path) != agent.get("sha256")
        weights = path and _in_repo(self.repo, (WEIGHTS / f"{path.stem}.pt").as_posix(), WEIGHTS, ".pt")
        run = _runs(self.repo).get(_sha256(weights)) if weights else None
        entry = entry_path.resolve()
        # An entry outside the repository (a test's or the service's scratch folder) has no commit.
        commit = self._added.get(entry.relative_to(self.repo).as_posix()) if entry.is_relative_to(self.repo) else None
        return Provenance(
            agent_file=path and path.relative_to(self.repo).as_posix(),
            agent_changed=changed,
            weights=weights and weights.relative_to(self.repo).as_posix(),
            run=run,
            commit=commit,
        )
