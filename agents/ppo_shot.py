"""Reference agent: PPO (Stable-Baselines3) trained on Shot-v0 (`football-bench train ppo --task shot`).

It acts with `weights/ppo_shot.pt`, the acting network of seed 0 of the full reproduction
(`results/reproduce-full/runs/ppo-shot-seed0`, docs/results.md).
"""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("weights") / "ppo_shot.pt", name="ppo")
