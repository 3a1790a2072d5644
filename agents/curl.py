"""Reference agent for Chip-v0: slow lobs curled around the wall by full sidespin, fixed by hand.

dr = 1 and 3: a 22 m/s kick at 26 degrees of elevation, aimed 21 degrees off the line to the
goal centre towards the required side, with the spin cap's sidespin about the vertical, so the
ball rises past the wall's corner and curls back towards the goal. dr = 2: the heuristic agent's
lob over the wall. One kick shape for every distance: it shows how far a hand-made curl gets, and
it is where IRRL's Chip-v0 actor starts (its config's ``start_agent = "curl"``). The kick law is
library code (``football_bench.tasks.chip_v0.curl_law``, through ``football_bench.kicks``).
"""

from football_bench.kicks import CurlAgent as Agent

__all__ = ["Agent"]
