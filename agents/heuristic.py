"""Reference agent: aims with vacuum ballistics and no spin, to anchor the scale.

Pass-v0: kick at 20 degrees of elevation towards where the runner will be when a vacuum
flight at that elevation lands. Chip-v0: dr = 2 lobs through a point 0.5 m above the wall's
top and the goal centre; dr = 1 and 3 kick straight past the wall's required side towards the
nearest point of the goal that allows it, at 15 degrees. Shot-v0: a flat 30 m/s kick through the
goal-line point 3 m from the centre, 1.2 m high, on the side away from the keeper. Drag and Magnus
lift are ignored: the misses show how much they matter. The kick laws are library code (each task's
``kick_laws``, through ``football_bench.kicks``).
"""

from football_bench.kicks import HeuristicAgent as Agent

__all__ = ["Agent"]
