"""Names and paths of the shared MJCF assets (the menagerie convention); each task names its own scene.

The scenes live in the repository's ``assets/`` and ship inside the package as
``football_bench.assets`` (``pyproject.toml`` maps the folder), so they are found with
``importlib.resources`` wherever the package is installed. ``REPO_ROOT`` is only for the
commands that work on a checkout (the leaderboard, ``reproduce``, ``diagnose``'s planners).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def _checkout_root() -> Path:
    """The checkout an editable install runs from, else the working directory (an installed wheel)."""
    root = Path(__file__).resolve().parent.parent
    return root if (root / "pyproject.toml").is_file() else Path.cwd()


REPO_ROOT: Path = _checkout_root()
AGENTS_DIR: Path = REPO_ROOT / "agents"
"""The reference agents (agent files of the submission contract); not part of the package."""
ASSETS_DIR: Path = Path(str(resources.files("football_bench.assets")))
"""A real folder: MuJoCo resolves the scenes' includes on the file system."""

BALL_XML: Path = ASSETS_DIR / "ball.xml"
SCENE_FLIGHT_XML: Path = ASSETS_DIR / "scene_flight.xml"

BALL_PART_BODY: str = "ball"
"""The ball's body inside ``ball.xml``; copies attached by the engine are prefixed ``ball<i>/``."""
BALL_BODY: str = "ball"
"""The ball's body in the scene files (attached without a prefix, so dm_control users find it as ``"ball"``)."""
BALL_GEOM: str = "ball"
GOAL_BODY: str = "goal/goal"
PITCH_BODY: str = "pitch/pitch"
