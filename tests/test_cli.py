"""The command line as a user meets it: help on every argument, task ids in both forms, and a clear
one-line error (never a traceback, nothing written) for a file that is missing, a folder or empty."""

from __future__ import annotations

import argparse
import secrets
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from football_bench.cli import build_parser, main
from football_bench.constants import AGENTS_DIR
from football_bench.tasks import TASKS, get_task

AGENT = str(AGENTS_DIR / "heuristic.py")
TASK = next(iter(TASKS.values())).id


def _parsers(
    parser: argparse.ArgumentParser, name: str = "football-bench"
) -> Iterator[tuple[str, argparse.ArgumentParser]]:
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _parsers(sub, f"{name} {sub_name}")


def test_every_argument_has_help():
    missing = [
        f"{name}: {action.dest}"
        for name, parser in _parsers(build_parser())
        for action in parser._actions
        if not isinstance(action, argparse._SubParsersAction) and not action.help
    ]
    assert not missing, missing


def test_task_ids_are_taken_in_both_forms(capsys):
    parser = build_parser()
    for task in TASKS.values():
        for text in (task.name, task.id, f"football_bench/{task.id}"):
            assert parser.parse_args(["validate", AGENT, "--task", text]).task == task.name
            assert parser.parse_args(["render", AGENT, "--task", text, "--out", "k.png"]).task == task.name
            assert get_task(text) is task
    with pytest.raises(SystemExit) as exit_info:
        parser.parse_args(["validate", AGENT, "--task", "Nothing-v0"])
    assert exit_info.value.code == 2 and "invalid choice: 'Nothing-v0'" in capsys.readouterr().err


def _seed_file(tmp: Path) -> Path:
    path = tmp / "seed.txt"
    path.write_text(f"{secrets.randbits(128)}\n")
    return path


# Each command with the file it reads (or writes) in place of f; the kinds of bad file it must refuse,
# all three where none are named (a missing --data folder or hidden seed file is one these commands
# make, so those are left out).
COMMANDS: dict[str, tuple[Callable[[Path, str], list[str]], tuple[str, ...]]] = {
    "validate": (lambda tmp, f: ["validate", f, "--task", TASK], ("missing", "folder", "empty")),
    "evaluate": (lambda tmp, f: ["evaluate", f, "--task", TASK, "--quiet", "--out", str(tmp / "r.json")], ()),
    "evaluate --hidden-seed-file": (
        lambda tmp, f: ["evaluate", AGENT, "--task", TASK, "--hidden", "--hidden-seed-file", f, "--quiet"],
        (),
    ),
    "render": (lambda tmp, f: ["render", f, "--task", TASK, "--out", str(tmp / "k.png")], ()),
    "submit": (lambda tmp, f: ["submit", f], ()),
    "submit --token-file": (
        lambda tmp, f: ["submit", AGENT, "--server", "http://127.0.0.1:9", "--token-file", f, "--no-wait"],
        (),
    ),
    "compare": (lambda tmp, f: ["compare", f, f], ()),
    "diagnose": (lambda tmp, f: ["diagnose", f, "--out", str(tmp / "out")], ()),
    "train --config": (lambda tmp, f: ["train", "irrl", "--task", TASK, "--config", f, "--out", str(tmp / "run")], ()),
    "leaderboard verify --hidden-seed-file": (
        lambda tmp, f: ["leaderboard", "verify", AGENT, "--task", TASK, "--hidden-seed-file", f],
        (),
    ),
    "leaderboard verify --signing-key": (
        lambda tmp, f: ["leaderboard", "verify", AGENT, "--hidden-seed-file", str(_seed_file(tmp)), "--signing-key", f],
        (),
    ),
    "leaderboard register-seed": (
        lambda tmp, f: ["leaderboard", "register-seed", "--hidden-seed-file", f],
        ("folder", "empty"),
    ),
    "serve worker --hidden-seed-file": (
        lambda tmp, f: ["serve", "worker", "--check", "--data", str(tmp / "data"), "--hidden-seed-file", f],
        (),
    ),
    "serve create-user --data": (lambda tmp, f: ["serve", "create-user", "bob", "--data", f], ("empty",)),
    "serve --data": (lambda tmp, f: ["serve", "--data", f, "--port", "9", "--workers", "0"], ("empty",)),
    # Outputs: a folder where a file is written, or a file where a folder is, refused before any work.
    "evaluate --out": (lambda tmp, f: ["evaluate", AGENT, "--task", TASK, "--quiet", "--out", f], ("folder",)),
    "evaluate --plots": (lambda tmp, f: ["evaluate", AGENT, "--task", TASK, "--quiet", "--plots", f], ("empty",)),
    "render --out": (lambda tmp, f: ["render", AGENT, "--task", TASK, "--out", f], ("folder",)),
    "train --out": (lambda tmp, f: ["train", "irrl", "--task", TASK, "--out", f], ("empty",)),
    "reproduce --out": (lambda tmp, f: ["reproduce", "--budget", "smoke", "--report-only", "--out", f], ("empty",)),
    "reproduce --report": (
        lambda tmp, f: ["reproduce", "--budget", "smoke", "--report-only", "--report", f],
        ("folder",),
    ),
    "diagnose --out": (lambda tmp, f: ["diagnose", str(AGENTS_DIR), "--out", f], ("empty",)),
}
AGENT_PROCESS = ("validate", "evaluate", "render")
"""An empty agent file is refused by the agent's own process (seconds to start): those cases are slow."""
AGENT_PROCESS = ("validate", "evaluate", "render")
"""An empty agent file is refused by the agent's own process (seconds to start): those cases are slow."""
# Outputs: a file written where a folder is (or a folder where a file is), refused before any work.
OUTPUT_CASES = {
    "evaluate --out": (["evaluate", AGENT, "--task", TASK, "--quiet", "--out"], "folder"),
    "evaluate --plots": (["evaluate", AGENT, "--task", TASK, "--quiet", "--plots"], "empty"),
    "render --out": (["render", AGENT, "--task", TASK, "--out"], "folder"),
    "train --out": (["train", "irrl", "--task", TASK, "--out"], "empty"),
    "reproduce --out": (["reproduce", "--budget", "smoke", "--report-only", "--out"], "empty"),
    "reproduce --report": (["reproduce", "--budget", "smoke", "--report-only", "--report"], "folder"),
    "diagnose --out": (["diagnose", str(AGENTS_DIR), "--out"], "empty"),
}
for _name, (_argv, _kind) in OUTPUT_CASES.items():
    COMMANDS[_name] = ((lambda argv: lambda tmp, f: [*argv, f])(_argv), (_kind,))
CASES = [
    pytest.param(
        command,
        kind,
        id=f"{command}-{kind}",
        marks=[pytest.mark.slow] if kind == "empty" and command in AGENT_PROCESS else [],
    )
    for command, (_, kinds) in COMMANDS.items()
    for kind in kinds or ("missing", "folder", "empty")
]


@pytest.mark.parametrize(("command", "kind"), CASES)
def test_a_bad_file_gets_a_clear_error_and_nothing_is_written(command, kind, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("FOOTBALL_BENCH_HIDDEN_SEED", raising=False)
    monkeypatch.delenv("FOOTBALL_BENCH_TOKEN", raising=False)
    work = tmp_path / "work"
    work.mkdir()
    bad = tmp_path / {"missing": "missing.py", "folder": "folder", "empty": "empty.py"}[kind]
    if kind == "folder":
        bad.mkdir()
    elif kind == "empty":
        bad.write_text("")
    argv, _ = COMMANDS[command]
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    rc = main(argv(work, str(bad)))
    err = capsys.readouterr().err
    assert rc != 0
    assert "Traceback" not in err and err.startswith("football-bench: error: ") and err.count("\n") == 1, err
    assert bad.name in err, err
    written = [p for p in sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) if p not in before]
    assert written in ([], [Path("work/seed.txt")]), written  # the verify case's own good seed


def test_compare_on_a_folder_names_it(tmp_path, capsys):
    assert main(["compare", str(tmp_path), str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert err == f"football-bench: error: {tmp_path}: cannot be read (Is a directory).\n"


def test_an_unexpected_error_is_one_line_not_a_traceback(tmp_path, capsys, monkeypatch):
    """A bug of football-bench itself (here: a command that raises KeyError) still ends in one message
    that says what happened and how to see the traceback."""

    def broken(args: argparse.Namespace) -> int:
        raise KeyError("a")

    monkeypatch.setattr("football_bench.cli._compare", broken)
    assert main(["compare", str(tmp_path), str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "KeyError" in err and "FOOTBALL_BENCH_TRACEBACK=1" in err and "Traceback" not in err
