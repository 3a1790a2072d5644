"""The docs agree with what they report: every table of docs/results.md is generated from its result files,
and the README and docs link only to files of the repository."""

from __future__ import annotations

import re

import imageio.v3 as iio
import pytest

from football_bench import results_doc
from football_bench.constants import REPO_ROOT
from football_bench.reproduce import ALGORITHMS, BEGIN, BUDGETS, END, plan, report
from football_bench.tasks import TASKS

DOCS = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


@pytest.fixture(scope="module")
def doc() -> str:
    return results_doc.DOC.read_text()


def test_results_tables_equal_their_result_files(doc):
    """Regenerating the tables from the leaderboard entries and the reproduction's runs changes nothing."""
    assert results_doc.render(doc) == doc, "stale tables: run python -m football_bench.results_doc"
    blocks = set(results_doc.BLOCK.findall(doc))
    assert blocks <= set(results_doc.tables())
    with_entries = {p.name for p in results_doc.ENTRIES.iterdir()}
    assert {f"headline-{t}" for t in with_entries} | {"ablations", "breakdown-chip"} <= blocks


@pytest.mark.slow
def test_reproduction_section_equals_its_runs(doc, tmp_path):
    """The generated section of ``football-bench reproduce --budget full``, rebuilt from the committed runs of
    every task (slow: rliable's bootstraps, the probability of improvement's above all, take tens of seconds)."""
    budget = BUDGETS["full"]
    out = REPO_ROOT / "results" / "reproduce-full"
    text = report(plan(budget, ALGORITHMS, tuple(TASKS)), budget, out, tmp_path / "results.md", tmp_path / "media")
    assert doc[doc.index(BEGIN) : doc.index(END) + len(END)] == text.rstrip("\n")
    # rliable's pictures over every task: intervals, IRRL's probability of improvement, performance profiles
    for kind in ("intervals", "improvement", "profiles"):
        plot = tmp_path / "media" / f"reproduce_full_{'-'.join(TASKS)}_{kind}.png"
        assert f"](media/{plot.name})" in text
        image = iio.imread(plot)
        assert image.shape[0] > 200 and image.std() > 0


def test_every_number_in_a_table_is_generated(doc):
    """No hand-written figure in docs/results.md's tables: a row with a number outside code lies inside a
    generated block."""
    blocks = [m.span() for m in results_doc.BLOCK.finditer(doc)] + [(doc.index(BEGIN), doc.index(END))]
    offset = 0
    for line in doc.splitlines(keepends=True):
        prose = re.sub(r"`[^`]*`|\]\([^)]*\)", "", line)
        if line.startswith("|") and re.search(r"\d", prose):
            assert any(a <= offset < b for a, b in blocks), line
        offset += len(line)


def test_a_stale_table_is_caught(monkeypatch, tmp_path, capsys):
    current = results_doc.DOC.read_text()
    stale = tmp_path / "results.md"
    stale.write_text(current.replace("| test states |", "| test states (old) |", 1))
    monkeypatch.setattr(results_doc, "DOC", stale)
    assert results_doc.main(["--check"]) == 1 and "stale" in capsys.readouterr().err
    assert results_doc.main([]) == 0 and stale.read_text() == current


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_docs_link_only_to_files_of_the_repository(path):
    text = path.read_text()
    assert "../shared" not in text
    for target in LINK.findall(text):
        if target.startswith(("http://", "https://", "mailto:")):
            continue
        linked = (path.parent / target).resolve()
        assert linked.exists(), f"{path.name} links to {target}, not in the repository"


def test_readme_defines_the_metrics_and_cites_the_paper():
    readme = (REPO_ROOT / "README.md").read_text()
    for metric in ("Re", "t_a", "R_r", "R_r@50"):
        assert re.search(rf"^\| \*\*{re.escape(metric)}\*\* \|", readme, re.M), metric
    assert "4/9" in readme and "Frontiers in Neurorobotics" in readme and "CC BY 4.0" in readme
    first, second = re.findall(r"^```bash\n(.*?)\n(.*?)\n```", readme, re.M | re.S)[0]
    assert first.startswith("./setup.sh && ") and "agents/irrl_" in first
    ci = (REPO_ROOT / ".ci" / "run").read_text()
    test_command = second.split("#")[0].strip()
    assert test_command in ci.splitlines(), "the README's test command is what .ci/run runs"


def test_benchmark_page_defines_the_protocol():
    page = (REPO_ROOT / "docs" / "benchmark.md").read_text()
    for part in ("## Physics", "## The tasks", "## Evaluation protocol", "## Trust", "## Decisions"):
        assert part in page
