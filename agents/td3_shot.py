"""Reference agent: TD3 (Stable-Baselines3) trained on Shot-v0 (`football-bench train td3 --task shot`).

It acts with `weights/td3_shot.pt`, the acting network of seed 0 of the full reproduction
(`results/reproduce-full/runs/td3-shot-seed0`, docs/results.md).
"""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("weights") / "td3_shot.pt", name="td3")
