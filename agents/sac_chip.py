"""Reference agent: SAC (Stable-Baselines3) trained on Chip-v0 (`football-bench train sac --task chip`).

It acts with `weights/sac_chip.pt`, the acting network of seed 0 of the full reproduction
(`results/reproduce-full/runs/sac-chip-seed0`, docs/results.md).
"""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("weights") / "sac_chip.pt", name="sac")
