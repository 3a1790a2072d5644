"""The package as users get it: ``python -m build`` makes a wheel and an sdist that hold everything the
library loads, and the wheel, installed alone into a fresh virtual environment outside the checkout,
evaluates, renders, trains and makes both engines' gymnasium environments (slow: on each Python found)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import imageio.v3 as iio
import pytest

import football_bench
from football_bench.constants import REPO_ROOT

PYTHONS = ("3.11", "3.12", "3.13")
"""The versions ``requires-python`` admits that the wheel is tested on."""
AGENT = '''"""A numpy agent outside the checkout: the library's vacuum-ballistic kick laws."""

import numpy as np

from football_bench.tasks import get_task


class Agent:
    name = "heuristic"

    def __init__(self, spec):
        self.kicks = get_task(spec.task_id).kick_laws()["heuristic"]

    def act(self, obs):
        return self.kicks(np.asarray(obs, dtype=np.float64)).astype(np.float32)
'''
GYM_CHECK = """
import gymnasium as gym
import numpy as np

import football_bench
from football_bench import constants

assert constants.BALL_XML.is_relative_to({site!r}), constants.BALL_XML
for engine in ("fast", "mujoco"):
    for env_id in ("football_bench/Pass-v0", "football_bench/Chip-v0"):
        env = gym.make(env_id, engine=engine)
        env.reset(seed=1)
        _, reward, terminated, _, info = env.step(np.zeros(6, dtype=np.float32))
        assert terminated and np.isfinite(reward), (env_id, engine, reward)
print("gymnasium ok", football_bench.__version__)
"""


def _run(cmd: list[str | Path], cwd: Path, timeout: float = 600) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    proc = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc.stdout


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """``python -m build``: the sdist, and the wheel built from it (so from a clean tree)."""
    out = tmp_path_factory.mktemp("dist")
    _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", out], REPO_ROOT)
    (sdist,), (wheel,) = sorted(out.glob("*.tar.gz")), sorted(out.glob("*.whl"))
    return wheel, sdist


def _packages() -> set[str]:
    """Every package of the source tree, and the scenes' folder mapped into it."""
    found = {".".join(p.parent.relative_to(REPO_ROOT).parts) for p in (REPO_ROOT / "football_bench").rglob("*.py")}
    return {p for p in found if "__pycache__" not in p} | {"football_bench.assets"}


def test_wheel_and_sdist_hold_what_the_library_loads(dist):
    wheel, sdist = dist
    assert wheel.name == f"football_bench-{football_bench.__version__}-py3-none-any.whl"
    names = set(zipfile.ZipFile(wheel).namelist())
    scenes = {f"football_bench/assets/{p.name}" for p in (REPO_ROOT / "assets").glob("*.xml")}
    configs = {
        f"football_bench/algorithms/configs/{p.name}"
        for p in (REPO_ROOT / "football_bench/algorithms/configs").glob("*.toml")
    }
    assert len(scenes) >= 8 and len(configs) >= 9
    assert scenes | configs | {"football_bench/evaluation/result.schema.json", "football_bench/kicks.py"} <= names
    assert {".".join(Path(n).parent.parts) for n in names if n.endswith("/__init__.py")} == _packages()
    assert any(n.endswith("licenses/LICENSE") for n in names)
    assert not [n for n in names if n.startswith(("agents/", "tests/", "leaderboard/", "results/", "assets/"))]
    with tarfile.open(sdist) as tar:
        members = {Path(*Path(m).parts[1:]).as_posix() for m in tar.getnames()}
    assert {"LICENSE", "README.md", "pyproject.toml", "assets/scene_chip.xml", "football_bench/kicks.py"} <= members
    assert "football_bench/algorithms/configs/irrl_chip.toml" in members


def test_citation_and_license_match_the_package():
    citation = (REPO_ROOT / "CITATION.cff").read_text()
    assert f"version: {football_bench.__version__}\n" in citation and "Frontiers in Neurorobotics" in citation
    project = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and "MIT License" in (REPO_ROOT / "LICENSE").read_text()
    assert project["requires-python"] == ">=3.11"
    assert {f"Programming Language :: Python :: {v}" for v in PYTHONS} <= set(project["classifiers"])


def _interpreter(version: str) -> str | None:
    """A working ``python<version>``: on PATH, or one of pyenv's installed versions."""
    candidates = [shutil.which(f"python{version}")]
    candidates += sorted(str(p) for p in Path.home().glob(f".pyenv/versions/{version}.*/bin/python{version}"))
    for candidate in filter(None, candidates):
        probe = subprocess.run([candidate, "-c", "import sys; print(sys.version_info[:2])"], capture_output=True)
        if probe.returncode == 0:
            return candidate
    return None


@pytest.mark.slow
@pytest.mark.parametrize("version", PYTHONS)
def test_wheel_alone_runs_outside_the_checkout(version, dist, tmp_path):
    """A fresh venv with the wheel and its dependencies (on 3.11 with the rl and render extras and the CPU
    torch setup.sh takes; elsewhere the core, gymnasium and PNG writing only, no torch): evaluate an agent
    file written here, render a PNG of the MuJoCo scene, make both engines' gymnasium envs, and on 3.11
    train from a packaged config."""
    wheel, python = dist[0], _interpreter(version)
    if python is None:
        pytest.skip(f"no Python {version} here")
    venv, work = tmp_path / "venv", tmp_path / "work"
    work.mkdir()
    _run([python, "-m", "venv", venv], work)
    pip = [venv / "bin" / "python", "-m", "pip", "install", "--quiet"]
    if version == "3.11":
        torch_pin = work / "constraints.txt"
        torch_pin.write_text("torch==2.13.0\n")
        _run([*pip, "--constraint", torch_pin, f"{wheel}[rl,render]"], work)
    else:
        _run([*pip, wheel, "gymnasium>=1.1", "imageio", "pillow"], work)
    cli = venv / "bin" / "football-bench"
    assert _run([cli, "--version"], work).strip() == f"football-bench {football_bench.__version__}"

    (work / "agent.py").write_text(AGENT)
    _run([cli, "evaluate", "agent.py", "--task", "all", "--out", "r.json", "--quiet"], work)
    for task in ("pass", "chip"):
        metrics = json.loads((work / f"r.{task}.json").read_text())["metrics"]
        entry = json.loads((REPO_ROOT / "leaderboard" / "entries" / task / "heuristic.self.json").read_text())
        assert metrics["successes"] == entry["metrics"]["successes"], task

    _run([cli, "render", "agent.py", "--task", "chip", "--out", "kick.png", "--width", "160", "--height", "120"], work)
    image = iio.imread(work / "kick.png")
    assert image.shape[:2] == (120, 160) and image.std() > 5

    site = _run([venv / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], work)
    (work / "gym_check.py").write_text(GYM_CHECK.format(site=site.strip()))
    assert "gymnasium ok" in _run([venv / "bin" / "python", "gym_check.py"], work)

    if version == "3.11":
        budget = ["--total-samples", "256", "--eval-every", "256", "--validation-states", "50", "--hidden", "16", "16"]
        _run([cli, "train", "irrl", "--task", "chip", "--out", "run", "--quiet", *budget], work)
        assert json.loads((work / "run" / "start_agent.json").read_text())["file"] == "curl"
        assert (work / "run" / "policy.pt").is_file()
