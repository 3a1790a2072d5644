"""Reference agent: DDPG (Stable-Baselines3) trained on Pass-v0 (`football-bench train ddpg --task pass`).

It acts with `weights/ddpg_pass.pt`, the acting network of seed 0 of the full reproduction
(`results/reproduce-full/runs/ddpg-pass-seed0`, docs/results.md).
"""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("weights") / "ddpg_pass.pt", name="ddpg")
