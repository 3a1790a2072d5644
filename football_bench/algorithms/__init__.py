"""Learners: IRRL (``irrl.py``), the Stable-Baselines3 baselines (``baselines.py``), training runs (``train.py``).

The names below are plain constants so that the command line can offer them without importing torch.
"""

BASELINES = ("ddpg", "ppo", "td3", "sac")
"""The Stable-Baselines3 learners of ``baselines.py``."""
TRAINABLE = ("irrl", *BASELINES)
"""What ``football-bench train`` trains."""
REPRODUCED = ("irrl", "irrl-scratch", "irrl-k1", "irrl-target", "ddpg", "td3", "sac", "ppo")
"""What ``football-bench reproduce`` compares, in table order (the paper's ablations: ``irrl-k1``, IRRL with
K = 1; ``irrl-target``, IRRL with target networks; ``irrl-scratch``, IRRL's ``scratch`` setting, without the start
agent, on the tasks that have one)."""
