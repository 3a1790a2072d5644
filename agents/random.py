"""Reference agent: uniformly random actions, a deterministic function of each observation.

Anchors the bottom of the scale. Each observation row, with the seed given to ``reset``,
seeds its own generator, so ``act`` gives the same action for the same observation.
"""

from __future__ import annotations

import hashlib

import numpy as np


class Agent:
    name = "random"
    category = "baseline"

    def __init__(self, spec) -> None:
        self.action_dim = spec.action_dim
        self.seed = 0

    def reset(self, seed: int) -> None:
        self.seed = seed

    def act(self, obs: np.ndarray) -> np.ndarray:
        salt = self.seed.to_bytes(8, "little")
        out = np.empty((obs.shape[0], self.action_dim), dtype=np.float32)
        for i, row in enumerate(np.ascontiguousarray(obs, dtype=np.float32)):
            digest = hashlib.sha256(salt + row.tobytes()).digest()
            out[i] = np.random.default_rng(int.from_bytes(digest[:8], "little")).uniform(-1, 1, self.action_dim)
        return out
