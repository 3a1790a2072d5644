"""Thin adapters from the tasks to RL interfaces: gymnasium (single and vector) and dm_env."""

from __future__ import annotations

import gymnasium as gym

ENV_IDS = ("football_bench/Pass-v0", "football_bench/Chip-v0", "football_bench/Shot-v0")


def register_envs() -> None:
    """Register the gymnasium ids (idempotent)."""
    for env_id, cls in zip(ENV_IDS, ("Pass", "Chip", "Shot"), strict=True):
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point=f"football_bench.envs.gym_env:{cls}Env",
                vector_entry_point=f"football_bench.envs.gym_env:{cls}VectorEnv",
                disable_env_checker=False,
            )
