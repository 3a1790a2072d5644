"""The evaluation harness: determinism, the official states, bad agents, result files,
statistics against statsmodels, comparisons and the hidden seed."""

from __future__ import annotations

import json
import math
import stat
from pathlib import Path

import numpy as np
import pytest
from statsmodels.stats.contingency_tables import mcnemar
from statsmodels.stats.proportion import proportion_confint

import football_bench
from football_bench.cli import main
from football_bench.constants import AGENTS_DIR, REPO_ROOT
from football_bench.evaluation import (
    PUBLIC,
    CompareError,
    ResultFileError,
    compare,
    evaluate,
    hidden_seed,
    load_agent,
    paired_comparison,
    read_result,
    wilson_interval,
    write_result,
)
from football_bench.evaluation import results as results_module
from football_bench.evaluation.protocol import HIDDEN_SEED_ENV, Seed
from football_bench.evaluation.report import CEILING, CEILING_RESULTS, ceiling_metrics, format_result
from football_bench.evaluation.results import RESULT_MODE
from football_bench.tasks import TASKS, get_task, kick_to_action

AGENTS = AGENTS_DIR
BIG_SEED = 2**100 + 12345


class FixedKick:
    """An in-memory agent: a chip at the goal over the wall, 0.8 s of horizontal travel, from any state."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        horizontal = -obs[:, 0:2] / 1.25
        vel = np.column_stack([horizontal, np.full(len(obs), 8.0)])
        return kick_to_action(vel, np.zeros_like(vel)).astype(np.float32)


def test_official_test_states_are_pinned():
    for name, first in [
        ("pass", [-22.2326317103, 17.2924762844, 0.0, -1.005319059, 7.0525030622]),
        ("chip", [-18.9347277596, -16.7621866498, 0.0, 1.0, -12.0263523225, -10.6464674277, 1.2]),
        ("shot", [-9.7211082787, -22.4334921111, 0.0, 0.6587258595]),
    ]:
        task = get_task(name)
        states = task.sample_states(PUBLIC.streams(task)["test_states"], 1000)
        np.testing.assert_allclose(states[0], first, rtol=0, atol=1e-9)


def test_reliability_states_follow_the_spec():
    chip = get_task("chip").reliability_states()
    wall = chip[0, 4:6]
    assert np.linalg.norm(wall - [-10, -20]) == pytest.approx(9.15)
    assert wall[0] / wall[1] == pytest.approx(0.5)  # on the line from (-10, -20) to the goal
    assert chip[:, 3].tolist() == [1, 2, 3]
    assert get_task("pass").reliability_states()[:, 3:].tolist() == [[6, 0], [-6, 0], [0, 6], [0, -6]]
    shot = get_task("shot").reliability_states()
    assert shot.tolist() == [[0, -20, 0, 0], [-12, -22, 0, -0.5], [12, -25, 0, 1]]


@pytest.mark.parametrize(
    ("name", "key", "labels"),
    [
        ("pass", 1, ("runner +x", "runner -x", "runner +y", "runner -y")),
        ("chip", 2, ("dr=1 (-x side)", "dr=2 (over)", "dr=3 (+x side)")),
        ("shot", 3, ("(0, -20) keeper 0", "(-12, -22) keeper -0.5", "(12, -25) keeper 1")),
    ],
)
def test_each_task_keeps_its_seed_key_and_reliability_labels(name, key, labels):
    """The keys of the evaluation streams and the labels of the results are fixed forever: a task's key
    seeds exactly the streams it did (the test states pinned above depend on it)."""
    task = get_task(name)
    assert (task.seed_key, task.reliability_labels) == (key, labels)
    streams = PUBLIC.streams(task)
    expected = np.random.default_rng(np.random.SeedSequence([2023, key]).spawn(6)[1]).random(3)
    np.testing.assert_array_equal(streams["test_flights"].random(3), expected)


@pytest.mark.parametrize("agent_file", ["random.py", "heuristic.py"])
def test_same_agent_twice_gives_identical_results(agent_file, tmp_path):
    docs = []
    for i in range(2):
        out = tmp_path / f"r{i}.json"
        assert main(["evaluate", str(AGENTS / agent_file), "--task", "chip", "--out", str(out), "--quiet"]) == 0
        docs.append(read_result(out))
    assert docs[0]["metrics"] == docs[1]["metrics"]
    assert docs[0]["per_state"] == docs[1]["per_state"]
    assert docs[0]["agent"]["sha256"] == docs[1]["agent"]["sha256"]


def test_python_api_with_an_in_memory_agent(tmp_path, capsys):
    """An object with ``act`` evaluated quietly (no progress bar) by task id; ``Result.save`` writes its file
    (mode 0644, for sharing)."""
    result = football_bench.evaluate(FixedKick(), "Chip-v0", quiet=True)
    assert capsys.readouterr().err == ""
    path = result.save(tmp_path / "sub" / "r.json")
    assert read_result(path) == result.doc
    assert stat.S_IMODE(path.stat().st_mode) == RESULT_MODE == 0o644
    m = result.metrics
    assert 0.0 < m["Re"] < 1.0 and m["Re_ci95"][0] <= m["Re"] <= m["Re_ci95"][1]
    assert m["R_r"]["rates"][1] > 0.9  # the dr = 2 reliability state: this kick goes over, into the goal
    assert m["R_r"]["worst"] == 0.0  # and breaks dr = 1
    assert len(result.doc["per_state"]["test"]["success"]) == 1000
    assert result.doc["agent"]["file"] is None


BAD_AGENTS = {
    "syntax": ("class Agent(:\n    pass\n", "syntax error"),
    "no_agent": ("class Policy:\n    pass\n", "defines no `Agent`"),
    "ctor_raises": (
        "class Agent:\n    def __init__(self, spec):\n        raise RuntimeError('no weights')\n",
        r"`Agent\(spec\)` raised RuntimeError: no weights",
    ),
    "act_raises": (
        "class Agent:\n    def __init__(self, spec): pass\n    def act(self, obs): return 1 / 0\n",
        "`act` raised ZeroDivisionError",
    ),
    "wrong_shape": (
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs): return np.zeros((len(obs), 5))\n",
        r"expected \(\d+, 6\)",
    ),
    "wrong_dtype": (
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs): return np.zeros((len(obs), 6), dtype=int)\n",
        "dtype int64",
    ),
    "nan": (
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs):\n        a = np.zeros((len(obs), 6)); a[0, 3] = np.nan; return a\n",
        r"nan at \[0, 3\]",
    ),
    "out_of_range": (
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): pass\n"
        "    def act(self, obs): return np.full((len(obs), 6), 1.5)\n",
        r"outside \[-1, 1\]",
    ),
    "nondeterministic": (
        "import numpy as np\nclass Agent:\n    def __init__(self, spec): self.rng = np.random.default_rng()\n"
        "    def act(self, obs): return self.rng.uniform(-1, 1, (len(obs), 6))\n",
        "not deterministic",
    ),
}


@pytest.mark.parametrize("command", ["validate", "evaluate"])
@pytest.mark.parametrize("kind", [*BAD_AGENTS, "missing"])
def test_bad_agents_fail_clearly_and_write_nothing(kind, command, tmp_path, capsys):
    agent = tmp_path / f"{kind}.py"
    if kind != "missing":
        agent.write_text(BAD_AGENTS[kind][0])
    message = BAD_AGENTS.get(kind, (None, "no such agent file"))[1]
    out = tmp_path / "result.json"
    out.write_text("previous result")
    extra = ["--out", str(out), "--quiet"] if command == "evaluate" else []
    assert main([command, str(agent), "--task", "pass", *extra]) == 1
    err = capsys.readouterr().err
    assert str(agent) in err
    assert __import__("re").search(message, err), err
    assert out.read_text() == "previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [out.name] + ([agent.name] if kind != "missing" else [])
    )


def test_interrupted_write_leaves_no_partial_file(tmp_path, monkeypatch):
    doc = football_bench.evaluate(FixedKick(), "chip", progress=False).doc
    target = tmp_path / "r.json"
    write_result(doc, target)
    before = target.read_bytes()

    def interrupted_dump(obj, f, **kwargs):
        f.write('{"half": ')
        raise KeyboardInterrupt

    monkeypatch.setattr(results_module.json, "dump", interrupted_dump)
    with pytest.raises(KeyboardInterrupt):
        write_result(doc, target)
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.json"]


@pytest.fixture(scope="module")
def result_doc() -> dict:
    return football_bench.evaluate(FixedKick(), "chip", progress=False).doc


def test_result_file_round_trip_and_tampering(result_doc, tmp_path):
    path = write_result(result_doc, tmp_path / "r.json")
    assert read_result(path) == result_doc
    doc = json.loads(path.read_text())
    doc["metrics"]["Re"] = 0.99
    path.write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match="content hash mismatch"):
        read_result(path)
    del doc["metrics"]["R_r"]
    path.write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match="metrics: 'R_r' is a required property"):
        read_result(path)
    path.write_text("{not json")
    with pytest.raises(ResultFileError, match="not valid JSON"):
        read_result(path)
    path.write_text(json.dumps({**result_doc, "schema_version": 7}))
    with pytest.raises(ResultFileError, match="schema version 7"):
        read_result(path)


def test_write_refuses_an_invalid_document(result_doc, tmp_path):
    bad = {**result_doc, "metrics": {**result_doc["metrics"], "Re": 1.5}}
    with pytest.raises(ResultFileError, match="metrics/Re"):
        write_result(bad, tmp_path / "r.json")
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(("k", "n"), [(0, 1000), (3, 1000), (512, 1000), (982, 1000), (1000, 1000), (7, 9)])
def test_wilson_interval_matches_statsmodels(k, n):
    np.testing.assert_allclose(
        wilson_interval(k, n), proportion_confint(k, n, alpha=0.05, method="wilson"), rtol=1e-9, atol=1e-12
    )


@pytest.mark.parametrize(
    ("both", "only_a", "only_b", "neither"), [(900, 30, 12, 58), (10, 0, 5, 985), (50, 7, 7, 36), (995, 0, 0, 5)]
)
def test_mcnemar_matches_statsmodels(both, only_a, only_b, neither):
    a = np.array([1] * both + [1] * only_a + [0] * only_b + [0] * neither, dtype=bool)
    b = np.array([1] * both + [0] * only_a + [1] * only_b + [0] * neither, dtype=bool)
    cmp = paired_comparison(a, b)
    expected = mcnemar(np.array([[both, only_a], [only_b, neither]]), exact=True).pvalue
    assert cmp.mcnemar_p == pytest.approx(expected, rel=1e-9)
    assert cmp.difference == pytest.approx((only_a - only_b) / a.size)
    assert cmp.ci95[0] <= cmp.difference <= cmp.ci95[1]


def test_paired_interval_reduces_to_newcombe_unpaired_when_uncorrelated():
    # both * neither == only_a * only_b: phi = 0, and method 10 is the unpaired hybrid score interval.
    a = np.array([1] * 40 + [1] * 20 + [0] * 20 + [0] * 10, dtype=bool)
    b = np.array([1] * 40 + [0] * 20 + [1] * 20 + [0] * 10, dtype=bool)
    p1 = p2 = 60 / 90
    l1, u1 = proportion_confint(60, 90, method="wilson")
    lo, hi = paired_comparison(a, b).ci95
    assert lo == pytest.approx(-math.hypot(p1 - l1, u1 - p2))
    assert hi == pytest.approx(math.hypot(u1 - p1, p2 - l1))


def test_compare_refuses_unlike_results(result_doc):
    assert compare(result_doc, result_doc).difference == 0.0
    with pytest.raises(CompareError, match="different benchmark versions"):
        compare(result_doc, {**result_doc, "benchmark_version": 1})
    with pytest.raises(CompareError, match="different seeds"):
        compare(result_doc, {**result_doc, "seed": {**result_doc["seed"], "fingerprint": "0" * 64}})


def test_compare_cli(tmp_path, capsys):
    paths = []
    for name in ("random", "heuristic"):
        path = tmp_path / f"{name}.json"
        assert main(["evaluate", str(AGENTS / f"{name}.py"), "--task", "chip", "--out", str(path), "--quiet"]) == 0
        paths.append(str(path))
    capsys.readouterr()
    assert main(["compare", *paths]) == 0
    assert "exact McNemar test: p =" in capsys.readouterr().out
    other = tmp_path / "other.json"
    assert main(["evaluate", str(AGENTS / "random.py"), "--task", "pass", "--out", str(other), "--quiet"]) == 0
    assert main(["compare", paths[0], str(other)]) == 1


def test_hidden_seed_from_env_and_file(monkeypatch, tmp_path):
    monkeypatch.setenv(HIDDEN_SEED_ENV, str(BIG_SEED))
    assert hidden_seed() == Seed(BIG_SEED, "hidden")
    monkeypatch.delenv(HIDDEN_SEED_ENV)
    seed_file = tmp_path / "seed.txt"
    seed_file.write_text(f"{BIG_SEED}\n")
    assert hidden_seed(seed_file).value == BIG_SEED
    with pytest.raises(ValueError, match="no hidden seed"):
        hidden_seed()
    seed_file.write_text("12345")
    with pytest.raises(ValueError, match="at least 64 bits"):
        hidden_seed(seed_file)
    with pytest.raises(ValueError, match="inside the repository"):
        hidden_seed(REPO_ROOT / "README.md")


def test_hidden_seed_run_hides_the_seed(monkeypatch, tmp_path):
    monkeypatch.setenv(HIDDEN_SEED_ENV, str(BIG_SEED))
    out = tmp_path / "hidden.json"
    assert (
        main(["evaluate", str(AGENTS / "heuristic.py"), "--task", "pass", "--hidden", "--out", str(out), "--quiet"])
        == 0
    )
    doc = read_result(out)
    assert doc["seed"]["kind"] == "hidden" and doc["seed"]["value"] is None
    assert str(BIG_SEED) not in out.read_text()
    public = evaluate(load_agent(AGENTS / "heuristic.py", _spec("pass")).agent, "pass", progress=False)
    assert public.doc["seed"]["fingerprint"] != doc["seed"]["fingerprint"]


def _spec(name: str):
    from football_bench.evaluation import task_spec

    return task_spec(get_task(name))


def test_validate_reports_throughput(capsys):
    assert main(["validate", str(AGENTS / "random.py"), "--task", "pass"]) == 0
    assert "follows the contract for Pass-v0" in capsys.readouterr().out


def test_agent_file_named_in_result_relative_to_repo(tmp_path):
    out = tmp_path / "r.json"
    assert main(["evaluate", str(AGENTS / "random.py"), "--task", "pass", "--out", str(out), "--quiet"]) == 0
    doc = read_result(out)
    assert doc["agent"] == {
        "name": "random",
        "category": "baseline",
        "training_samples": None,
        "file": "agents/random.py",
        "sha256": __import__("hashlib").sha256((AGENTS / "random.py").read_bytes()).hexdigest(),
    }
    assert Path(doc["agent"]["file"]).name == "random.py"


def test_the_table_shows_the_benchmarks_ceiling_beside_the_papers():
    """Every task with a planner entry gets the ceiling column, holding that entry's Re; a task without one
    gets none."""
    assert ceiling_metrics("nosuchtask") is None
    for task in TASKS.values():
        doc = read_result(Path(str(CEILING_RESULTS).format(task=task.name)))
        header, re_row = format_result(doc).splitlines()[2:4]
        columns = header.split()[3:]  # after "metric", "this", "agent"
        assert columns[0] == CEILING and len(columns) == 1 + len(task.paper or {})
        assert re_row.split("]")[1].split()[:2] == [f"{100 * doc['metrics']['Re']:.1f}", "%"]
