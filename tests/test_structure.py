"""The package's structure: no import circle between its modules, and no module outside ``tasks/`` that
names a task (every registry derives from ``TASKS``)."""

from __future__ import annotations

import ast
import importlib.util
import pkgutil
import re
from pathlib import Path

import pytest

import football_bench
from football_bench.tasks import TASKS


def _modules() -> dict[str, tuple[Path, bool]]:
    """Every module under the package's folder by dotted name: its source file and whether it is a
    package's ``__init__``."""
    found = {"football_bench": (Path(football_bench.__file__), True)}
    for info in pkgutil.walk_packages(football_bench.__path__, "football_bench."):
        origin = importlib.util.find_spec(info.name).origin
        if origin and origin.endswith(".py"):
            found[info.name] = (Path(origin), info.ispkg)
    return found


MODULES = _modules()


def _is_module(name: str) -> bool:
    """Whether ``name`` is a module of the package; one mapped from another folder (``football_bench.assets``
    is the repository's ``assets/``) is added to ``MODULES`` when first met."""
    if name not in MODULES:
        try:
            spec = importlib.util.find_spec(name)
        except ModuleNotFoundError:
            return False
        if spec is None or not (spec.origin or "").endswith(".py"):
            return False
        MODULES[name] = (Path(spec.origin), spec.submodule_search_locations is not None)
    return True


def _target(name: str) -> str:
    """The package module that importing ``name`` (a module, or a name inside one) executes last."""
    while not _is_module(name):
        name = name.rpartition(".")[0]
    return name


def import_edges(module: str) -> set[str]:
    """The package modules ``module`` imports, at module level or inside functions. ``from P import x``
    is an edge to ``P.x`` when that is a module, else to ``P``; a package ``__init__``'s string constant
    that names one of its submodules (a lazy re-export table) is an edge to it too."""
    path, is_package = MODULES[module]
    package = module if is_package else module.rpartition(".")[0]
    edges = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            edges |= {_target(a.name) for a in node.names if a.name.split(".")[0] == "football_bench"}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, *([node.module] if node.module else [])])
            if base.split(".")[0] == "football_bench":
                edges |= {f"{base}.{a.name}" if _is_module(f"{base}.{a.name}") else _target(base) for a in node.names}
        elif is_package and isinstance(node, ast.Constant) and f"{module}.{node.value}" in MODULES:
            edges.add(f"{module}.{node.value}")
    return edges - {module}


def import_cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles = []
    for root in edges:
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(edges[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    cycles.append(sorted(component))
    return cycles


def test_the_cycle_finder_finds_a_cycle():
    assert import_cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


def test_the_package_has_no_import_cycle():
    """No two modules import each other, directly or through others: each module can be read (and
    imported) after the ones it needs."""
    edges: dict[str, set[str]] = {}
    while len(edges) < len(MODULES):  # modules met on the way are walked too
        edges |= {m: import_edges(m) for m in list(MODULES) if m not in edges}
    assert {"football_bench.algorithms.policy", "football_bench.evaluation.contract"} <= set(edges)
    assert "football_bench.evaluation.contract" in edges["football_bench.evaluation"]  # lazy re-exports count
    assert import_cycles(edges) == []


# --- no task named outside its own module ------------------------------------------------------------------


def _task_words() -> list[str]:
    return sorted({w for t in TASKS.values() for w in (t.name, t.id, t.id.split("-")[0])}, key=str.lower)


def _docstrings(tree: ast.AST) -> set[int]:
    """The ids of the docstring nodes of ``tree``: a module's, a class's or a function's first statement,
    and an attribute's (a string statement after an assignment)."""
    ids = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if not isinstance(body, list):
            continue
        for stmt in body:
            if (
                isinstance(stmt, ast.Expr)
                and isinstance(stmt.value, ast.Constant)
                and isinstance(stmt.value.value, str)
            ):
                ids.add(id(stmt.value))
    return ids


def task_mentions(source: str, words: list[str]) -> list[str]:
    """The string constants of ``source`` that name a task. Any string: one that holds a task's id
    (``Pass-v0``) or quotes a name as code (````pass````, ``"pass"``). A code string (f-string parts
    included) also: one that is a name, or holds one joined to other words as identifiers and paths join
    them (``irrl-pass``, ``entries/pass``, ``pass_x``, ``pass.json``). Prose may use the words as English
    ("pass --token-file"), as the task modules' names may not."""
    tree = ast.parse(source)
    docs = _docstrings(tree)
    names = "|".join(re.escape(w) for w in words)
    ids = "|".join(re.escape(t.id) for t in TASKS.values())
    anywhere = rf"({ids})|[`'\"]({names})[`'\"]"
    in_doc = re.compile(anywhere, re.I)
    in_code = re.compile(
        rf"{anywhere}|^\s*({names})\s*$|(?<![A-Za-z0-9])({names})([-_/]|\.[a-z])|[-_/.]({names})(?![A-Za-z0-9])", re.I
    )
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            pattern = in_doc if id(node) in docs else in_code
            if pattern.search(node.value):
                found.append(f"line {node.lineno}: {node.value[:80]!r}")
    return found


def test_the_mention_finder_sees_code_strings_and_quoted_docstring_names():
    words = _task_words()
    source = (
        'def f():\n    """Kick ``chip`` or pass the ball."""\n    return {"pass": 1, f"irrl-{x}-chip": 2, "a": 3}\n'
    )
    assert [m.split(":")[0] for m in task_mentions(source, words)] == ["line 2", "line 3", "line 3"]
    for code in ('"Shot-v0"', '"entries/pass"', '"irrl_chip.toml"', "\"a 'shot' b\"", 'f"{a}.pass"'):
        assert task_mentions(f"X = {code}", words), code
    assert task_mentions('"""To pass the wall, take a shot."""\nX = "or pass --token-file"\n', words) == []


@pytest.mark.parametrize(
    "path",
    sorted(p for p in Path(football_bench.__file__).parent.rglob("*.py") if "tasks" not in p.parts),
    ids=lambda p: str(p.relative_to(Path(football_bench.__file__).parent)),
)
def test_no_module_outside_the_tasks_names_a_task(path):
    """A task lives in its own module: the rest of the library derives what it needs from ``TASKS``, so a
    new task is one module and one scene, and a forgotten registry cannot silently treat it as another."""
    assert task_mentions(path.read_text(), _task_words()) == []
