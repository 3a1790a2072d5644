"""Reference agent: IRRL (the paper's algorithm) trained on Shot-v0 (`football-bench train irrl --task shot`).

It acts with `weights/irrl_shot.pt`, the greedy actor of the run documented in docs/results.md
(seed 0, also `results/reproduce-full/runs/irrl-shot-seed0`), trained with Shot-v0's default config:
started from `heuristic.py`'s kicks, the actor held for 40k states, the mirror fold (none in the
paper; docs/training.md), both learning rates decaying to a tenth. The saved policy records the fold,
so the agent acts through it.
"""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("weights") / "irrl_shot.pt", name="irrl")
