"""The MJCF scenes and parts (pitch, goal, wall, runner, passer, keeper, ball), shipped inside the package."""
