"""The leaderboard: refusals, ties, verification, deterministic builds, and the page in a real browser."""

from __future__ import annotations

import base64
import copy
import hashlib
import json
import re
import shutil
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey

import football_bench
from football_bench import leaderboard as lb
from football_bench.constants import REPO_ROOT
from football_bench.evaluation import ResultFileError, read_result, write_result
from football_bench.evaluation.harness import Result, metrics_from_outcomes
from football_bench.evaluation.protocol import N_RELIABILITY_FLIGHTS, Seed
from football_bench.evaluation.signing import check_signature, committed_public_key, sign, write_public_key
from football_bench.plots import evaluation_plots
from football_bench.provenance import Provenances
from football_bench.tasks import TASKS, get_task, kick_to_action
from tests.browser import chromium, column, console_errors, needs_chromium

BIG_SEED = 2**90 + 7


class Chipper:
    name = "chipper"
    category = "heuristic"

    def act(self, obs):
        vel = np.column_stack([-obs[:, 0:2] / 1.25, np.full(len(obs), 8.0)])
        return kick_to_action(vel, np.zeros_like(vel)).astype(np.float32)


@pytest.fixture(scope="module")
def chip_result() -> Result:
    return football_bench.evaluate(Chipper(), "chip", progress=False)


@pytest.fixture(scope="module")
def chip_doc(chip_result) -> dict:
    return chip_result.doc


def variant(doc: dict, name: str, successes: int) -> dict:
    """``doc`` renamed, with its first ``successes`` test states successful and its metrics recomputed."""
    d = copy.deepcopy(doc)
    d["agent"]["name"] = name
    test = d["per_state"]["test"]
    test["success"] = [int(i < successes) for i in range(len(test["success"]))]
    d["metrics"] = metrics_from_outcomes(d["per_state"], N_RELIABILITY_FLIGHTS, d["metrics"]["R_r"]["labels"])
    return d


@pytest.fixture
def root(tmp_path):
    (tmp_path / "entries").mkdir()
    return tmp_path


def test_submit_accepts_and_refuses_duplicates(chip_doc, root, tmp_path):
    src = write_result(chip_doc, tmp_path / "r.json")
    entry = lb.submit(src, root)
    assert entry == root / "entries" / "chip" / "chipper.self.json"
    assert read_result(entry) == chip_doc
    with pytest.raises(lb.SubmitError, match="already holds the self entry"):
        lb.submit(src, root)


def test_submit_refuses_tampered_files(chip_doc, root, tmp_path):
    src = write_result(chip_doc, tmp_path / "r.json")
    doc = json.loads(src.read_text())
    doc["metrics"]["Re"] = 0.99
    src.write_text(json.dumps(doc))
    with pytest.raises(ResultFileError, match="content hash"):
        lb.submit(src, root)
    assert not any((root / "entries").iterdir())


def test_submit_refuses_other_versions_and_seeds(chip_doc, root, tmp_path):
    other_version = write_result({**chip_doc, "benchmark_version": 1}, tmp_path / "v1.json")
    with pytest.raises(lb.SubmitError, match="benchmark version 1"):
        lb.submit(other_version, root)
    seed = Seed(5, "public")
    doc = {**chip_doc, "seed": {"kind": "public", "value": 5, "fingerprint": seed.fingerprint}}
    with pytest.raises(lb.SubmitError, match="not the public test seed 2023"):
        lb.submit(write_result(doc, tmp_path / "s5.json"), root)
    hidden = {
        **{k: v for k, v in chip_doc.items() if k != "per_state"},
        "seed": {"kind": "hidden", "value": None, "fingerprint": Seed(BIG_SEED, "hidden").fingerprint},
        "isolation": "sandbox",
    }
    with pytest.raises(lb.SubmitError, match="not the leaderboard's"):
        lb.submit(write_result(hidden, tmp_path / "h.json"), root)
    (root / "hidden_seed.sha256").write_text(Seed(BIG_SEED, "hidden").fingerprint + "\n")
    with pytest.raises(lb.SubmitError, match="no public key is registered"):
        lb.submit(write_result(hidden, tmp_path / "h.json"), root)
    key = Ed25519PrivateKey.generate()
    write_public_key(key, root / "verify_key.pub")
    with pytest.raises(lb.SubmitError, match="carries no Ed25519 signature"):
        lb.submit(write_result(hidden, tmp_path / "h.json"), root)
    assert lb.submit(write_result(sign(hidden, key), tmp_path / "h.json"), root).name == "chipper.verified.json"


def test_ties_share_a_rank(chip_doc, root):
    for name, successes in [("a", 600), ("b", 580), ("c", 400)]:
        write_result(variant(chip_doc, name, successes), root / "entries" / "chip" / f"{name}.self.json")
    rows = lb.ranked("Chip-v0", verified=False, root=root)
    assert [(r["doc"]["agent"]["name"], r["rank"], r["tied"]) for r in rows] == [
        ("a", 1, True),
        ("b", 1, True),
        ("c", 3, False),
    ]
    assert lb.tied(rows[0]["doc"], rows[1]["doc"]) and not lb.tied(rows[1]["doc"], rows[2]["doc"])
    assert "| 1 (tie) | a |" in lb.build_markdown(root)


def test_build_twice_gives_the_same_bytes(chip_doc, root, tmp_path):
    write_result(chip_doc, root / "entries" / "chip" / "chipper.self.json")
    media = tmp_path / "media"
    media.mkdir()
    for name in ("chipper_chip_landing.png", "kick.png"):
        (media / name).write_bytes(b"\x89PNG fake")
    first = [p.read_bytes() for p in lb.build(root, media)]
    second = [p.read_bytes() for p in lb.build(root, media)]
    assert first == second
    assert [p.name for p in (root / "site" / "media").iterdir()] == ["chipper_chip_landing.png"]  # captioned only
    assert "<figcaption>Where the 1,000 test kicks of chipper on Chip-v0 ended" in first[1].decode()


def test_verify_records_a_signed_verified_entry(root, tmp_path, monkeypatch, capsys):
    from football_bench.cli import main

    monkeypatch.setattr(lb, "LEADERBOARD_DIR", root)
    secrets = tmp_path / "secrets"
    seed_file = secrets / "hidden-seed"
    assert main(["leaderboard", "register-seed", "--hidden-seed-file", str(seed_file)]) == 0
    assert seed_file.is_file() and (secrets / "hidden-seed.ed25519").is_file()
    assert (seed_file.stat().st_mode & 0o077) == 0 and (root / "verify_key.pub").is_file()
    agent = tmp_path / "chipper.py"
    agent.write_text(
        "import numpy as np\nfrom football_bench.tasks import kick_to_action\n"
        "class Agent:\n    name = 'chipper'\n    def __init__(self, spec): pass\n"
        "    def act(self, obs):\n        v = np.column_stack([-obs[:, :2] / 1.25, np.full(len(obs), 8.0)])\n"
        "        return kick_to_action(v, np.zeros_like(v)).astype(np.float32)\n"
    )
    verify = ["leaderboard", "verify", str(agent), "--task", "chip", "--quiet", "--hidden-seed-file", str(seed_file)]
    assert main(verify) == 0
    entry = read_result(root / "entries" / "chip" / "chipper.verified.json")
    assert entry["seed"]["kind"] == "hidden" and entry["seed"]["value"] is None
    assert "per_state" not in entry and entry["isolation"] == "sandbox"
    check_signature(entry, committed_public_key(root / "verify_key.pub"))
    assert "Re" in capsys.readouterr().out
    assert [e.doc["agent"]["name"] for e in lb.entries(root)] == ["chipper"]


def test_model_based_entries_are_reference_lines_not_ranked(chip_doc, root):
    write_result(chip_doc, root / "entries" / "chip" / "chipper.self.json")
    planner = variant(chip_doc, "ceiling", 990)
    planner["agent"]["category"] = "model-based"
    write_result(planner, root / "entries" / "chip" / "ceiling.self.json")
    (board,) = lb.boards(root)
    assert [(verified, [r.doc["agent"]["name"] for r in rows]) for verified, rows in board.tables] == [
        (False, ["chipper"])
    ]
    markdown = lb.build_markdown(root, [board])
    references = markdown[markdown.index("## Chip-v0 — reference lines (not ranked)") :]
    assert "| ceiling (model-based ceiling, self-reported) | 99.0 [" in references
    assert "| paper: IRRL | 97.7 | 99.3 | — | — | the paper's reported figures" in references
    site = lb.build_site(root, root / "no-media", [board])
    assert 'id="chip-reference"' in site and "paper: IRRL: Re 97.7 %" in site  # the chart's legend
    assert site.count('class="bar"') == 1  # only the ranked entry has a bar


@pytest.mark.slow  # matplotlib draws 1,000 kicks and 600 flights
def test_every_evaluation_plot_labels_its_axes(chip_result, tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    labels, save = [], Figure.savefig

    def saved(fig: Figure, *args, **kwargs) -> None:
        labels.extend((ax.get_xlabel(), ax.get_ylabel(), ax.get_title()) for ax in fig.axes)
        save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", saved)
    paths = evaluation_plots(get_task("chip"), chip_result, tmp_path)
    assert [p.name for p in paths] == ["chipper_chip_landing.png", "chipper_chip_reliability.png"]
    assert len(labels) == 1 + len(chip_result.metrics["R_r"]["labels"])
    assert all(x and y and title for x, y, title in labels), labels


def test_provenance_follows_the_weights_to_their_training_run(tmp_path):
    repo = tmp_path / "repo"
    (repo / "agents" / "weights").mkdir(parents=True)
    (repo / "agents" / "mine.py").write_text("# an agent\n")
    (repo / "agents" / "weights" / "mine.pt").write_bytes(b"weights")
    runs = repo / "results" / "reproduce-full" / "runs"
    weights_sha = hashlib.sha256(b"weights").hexdigest()
    for seed, sha in ((0, "0" * 64), (1, weights_sha), (2, "2" * 64)):
        run = runs / f"mine-seed{seed}"
        run.mkdir(parents=True)
        config = {"task": "chip", "seed": seed, "total_samples": 1000, "time_budget_s": 60.0, "hidden": [8]}
        (run / "config.json").write_text(json.dumps(config))
        (run / "result.json").write_text(json.dumps({"agent": {"sha256": sha}, "run": {"cpu": "Z80", "cpu_count": 1}}))
        (run / "summary.json").write_text(json.dumps({"samples": 1024, "wall_time_s": 30.0}))
    other = runs / "other-seed0"
    other.mkdir()
    (other / "config.json").write_text(json.dumps({"task": "chip", "seed": 3, "total_samples": 5}))
    provs = Provenances(repo)
    entry = tmp_path / "e.json"
    doc = {"agent": {"file": "agents/mine.py", "sha256": hashlib.sha256(b"# an agent\n").hexdigest()}}
    p = provs.of(doc, entry)
    assert (p.agent_file, p.agent_changed, p.weights, p.commit) == (
        "agents/mine.py",
        False,
        "agents/weights/mine.pt",
        None,
    )
    assert p.run.folder == "results/reproduce-full/runs/mine-seed1" and p.run.seed == 1 and p.run.seeds == (0, 1, 2)
    assert (p.run.total_samples, p.run.samples, p.run.hardware) == (1000, 1024, "Z80, 1 CPUs")
    assert provs.of({"agent": {**doc["agent"], "sha256": "f" * 64}}, entry).agent_changed
    (repo / "secret.py").write_text("")
    for outside in ("../repo/agents/mine.py/..", "/etc/passwd", "../../etc/passwd", "agents", "secret.py", None, 7):
        p = provs.of({"agent": {"file": outside, "sha256": None}}, entry)
        assert (p.agent_file, p.weights, p.run) == (None, None, None), outside


@needs_chromium
def test_site_in_headless_chromium(chip_doc, root, tmp_path):
    from selenium.webdriver.common.by import By

    names = ["alpha", "bravo", "charlie", "delta"]
    for i, name in enumerate(names):
        write_result(variant(chip_doc, name, 200 + 150 * i), root / "entries" / "chip" / f"{name}.self.json")
    lb.build(root, tmp_path / "no-media")
    driver = chromium(tmp_path / "profile")
    try:
        driver.get((root / "site" / "index.html").as_uri())
        assert sorted(column(driver, "#chip-self", 1)) == names
        assert column(driver, "#chip-self", 1) == ["delta", "charlie", "bravo", "alpha"]  # ranked by Re
        header = driver.find_elements(By.CSS_SELECTOR, "#chip-self th")[1]
        header.click()
        assert column(driver, "#chip-self", 1) == sorted(names)
        header.click()
        assert column(driver, "#chip-self", 1) == sorted(names, reverse=True)
        driver.find_elements(By.CSS_SELECTOR, "#chip-self th")[3].click()  # Re, ascending
        assert column(driver, "#chip-self", 1) == ["alpha", "bravo", "charlie", "delta"]
        assert console_errors(driver) == []
    finally:
        driver.quit()


def _screenshot(driver, path: Path, width: int, height: int) -> None:
    """The page's top ``height`` pixels at ``width`` CSS pixels, as a PNG file."""
    shot = driver.execute_cdp_cmd(
        "Page.captureScreenshot",
        {
            "format": "png",
            "captureBeyondViewport": True,
            "clip": {"x": 0, "y": 0, "width": width, "height": height, "scale": 1},
        },
    )
    path.write_bytes(base64.b64decode(shot["data"]))


@pytest.mark.slow
@needs_chromium
def test_the_committed_board_on_a_phone_and_a_desktop(tmp_path):
    """The page of the repository's entries at 390 and 1400 px: no sideways scrolling, the task selector
    switches the tables, planners only among the references, every figure captioned and loaded, every
    link to a file of the repository; the screenshots are kept in docs/media."""
    from selenium.webdriver.common.by import By

    site = tmp_path / "site"
    (site / "media").mkdir(parents=True)
    page = lb.build_site()
    (site / "index.html").write_text(page)
    for image in re.findall(r'<img src="media/([^"]+)"', page):
        shutil.copyfile(REPO_ROOT / "docs" / "media" / image, site / "media" / image)
    for href in re.findall(r'<a href="([^"]+)"', page):
        assert (lb.LEADERBOARD_DIR / "site" / unquote(href)).resolve().is_file(), href
    driver = chromium(tmp_path / "profile")
    try:
        driver.get((site / "index.html").as_uri())
        tabs = driver.find_elements(By.CSS_SELECTOR, "nav.tasks button")
        assert [t.text for t in tabs] == [
            t.id for t in TASKS.values() if list((lb.LEADERBOARD_DIR / "entries").glob(f"{t.name}/*.json"))
        ]
        for width in (390, 1400):
            metrics = {"width": width, "height": 900, "deviceScaleFactor": 1, "mobile": width < 600}
            driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
            for tab in tabs:
                tab.click()
                name = tab.get_attribute("data-task")
                shown = [
                    s.get_attribute("data-task")
                    for s in driver.find_elements(By.CSS_SELECTOR, "section.task")
                    if s.is_displayed()
                ]
                assert shown == [name]
                assert driver.find_element(By.ID, f"{name}-verified").is_displayed()
                assert driver.execute_script("return document.documentElement.scrollWidth") <= width, (width, name)
                ranked_names = column(driver, f"#{name}-verified", 1) + column(driver, f"#{name}-self", 1)
                assert ranked_names and "planner" not in ranked_names
                assert "planner" in column(driver, f"#{name}-reference", 0)[0]
                commits = column(driver, f"#{name}-verified", lb.HEADERS.index("commit"))
                assert all(re.fullmatch(r"[0-9a-f]{7,}", c) for c in commits), commits  # the entries are committed
                for figure in driver.find_elements(By.CSS_SELECTOR, f"#task-{name} figure"):
                    assert figure.find_element(By.TAG_NAME, "figcaption").text.strip()
                for img in driver.find_elements(By.CSS_SELECTOR, f"#task-{name} img"):
                    assert driver.execute_script("return arguments[0].naturalWidth", img) > 0, img.get_attribute("src")
            tabs[width < 600].click()  # the phone shows the second task, through the selector
            height = min(
                driver.execute_script("return document.documentElement.scrollHeight"), 1800 if width < 600 else 2400
            )
            _screenshot(
                driver,
                REPO_ROOT / "docs" / "media" / f"leaderboard_{'phone' if width < 600 else 'desktop'}.png",
                width,
                height,
            )
        assert console_errors(driver) == []
    finally:
        driver.quit()
