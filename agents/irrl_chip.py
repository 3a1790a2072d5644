"""Reference agent: IRRL trained on Chip-v0 (`football-bench train irrl --task chip`).

The weights are `weights/irrl_chip.pt`, the greedy actor of the run documented in docs/results.md.
"""

from __future__ import annotations

from pathlib import Path

from football_bench.algorithms.policy import ActorAgent


class Agent(ActorAgent):
    name = "irrl"
    weights = Path(__file__).with_name("weights") / "irrl_chip.pt"
