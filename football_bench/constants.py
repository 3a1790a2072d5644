"""Names and paths of the MJCF assets, in one place (the menagerie convention)."""

from __future__ import annotations

from pathlib import Path

REPO_ROOT: Path = Path(__file__).resolve().parent.parent
ASSETS_DIR: Path = REPO_ROOT / "assets"
AGENTS_DIR: Path = REPO_ROOT / "agents"
"""The reference agents (agent files of the submission contract)."""

BALL_XML: Path = ASSETS_DIR / "ball.xml"
SCENE_FLIGHT_XML: Path = ASSETS_DIR / "scene_flight.xml"
SCENE_PASS_XML: Path = ASSETS_DIR / "scene_pass.xml"
SCENE_CHIP_XML: Path = ASSETS_DIR / "scene_chip.xml"

BALL_PART_BODY: str = "ball"
"""The ball's body inside ``ball.xml``; copies attached by the engine are prefixed ``ball<i>/``."""
BALL_BODY: str = "ball/ball"
"""The ball's body in the scene files (attached with prefix ``ball/``)."""
BALL_GEOM: str = "ball/ball"
RUNNER_BODY: str = "runner/runner"
WALL_BODY: str = "wall/wall"
GOAL_BODY: str = "goal/goal"
PITCH_BODY: str = "pitch/pitch"
