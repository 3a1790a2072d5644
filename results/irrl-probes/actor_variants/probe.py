"""One-off probe of three IRRL actor variants on Pass-v0 (docs/results.md, "Why IRRL fell short").

Not part of the package: it swaps IRRL's actor class for one of these, all on the ``ball`` head,
and trains with Pass-v0's config of before the spin change (spin free from the start):

- ``prior``: the actor's output is a residual on the heuristic agent's vacuum-ballistic,
  spinless kick (the last layer scaled by 0.01, so training starts at that kick).
- ``cubic``: the spin's magnitude is cubed, so near zero spin grad_a Q barely moves it.
- ``cubic-prior``: both.
- ``nospin-prior``: the prior, with spin held at zero for the whole run (today's Pass-v0 config
  plus the prior).

    python results/irrl-probes/actor_variants/probe.py cubic runs/probe-cubic
"""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import torch

from football_bench.algorithms import irrl
from football_bench.algorithms.irrl import IRRLConfig
from football_bench.algorithms.networks import Actor, ball_head
from football_bench.algorithms.train import train_irrl
from football_bench.constants import AGENTS_DIR
from football_bench.tasks import kick_to_action

_spec = importlib.util.spec_from_file_location("heuristic", AGENTS_DIR / "heuristic.py")
heuristic = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(heuristic)


def ball_head_inverse(a: np.ndarray) -> np.ndarray:
    """Raw outputs that ``ball_head`` maps to the actions ``a`` (kept off the open balls' edges)."""
    horizontal = a[:, 0:2]
    h = np.linalg.norm(horizontal, axis=1, keepdims=True)
    raw_h = horizontal / np.maximum(h, 1e-9) * np.arctanh(h.clip(0.0, 0.995))
    ratio = ((a[:, 2:3] + 1.0) / 2.0 / np.sqrt(1.0 - h.clip(0.0, 0.995) ** 2)).clip(1e-3, 1.0 - 1e-3)
    spin = a[:, 3:6]
    m = np.linalg.norm(spin, axis=1, keepdims=True)
    raw_w = spin / np.maximum(m, 1e-9) * np.arctanh(m.clip(0.0, 0.995))
    return np.concatenate([raw_h, np.log(ratio / (1.0 - ratio)), raw_w], axis=1)


def variant_actor(prior: bool, cubic: bool) -> type[Actor]:
    class VariantActor(Actor):
        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            if prior:
                with torch.no_grad():
                    self.net[-1].weight.mul_(0.01)
                    self.net[-1].bias.zero_()

        def forward(self, obs: torch.Tensor) -> torch.Tensor:
            raw = self.net(self.scale(obs))
            if prior:
                vel = heuristic.pass_kicks(obs.detach().numpy().astype(np.float64))
                start = ball_head_inverse(kick_to_action(vel, np.zeros_like(vel)))
                raw = raw + torch.as_tensor(start, dtype=torch.float32)
            a = ball_head(raw)
            if cubic:
                spin = a[..., 3:6]
                a = torch.cat([a[..., :3], spin * (spin * spin).sum(-1, keepdim=True)], dim=-1)
            return a

    return VariantActor


if __name__ == "__main__":
    variant, run_dir = sys.argv[1], sys.argv[2]
    irrl.Actor = variant_actor(prior="prior" in variant, cubic="cubic" in variant)
    spin_held = 300_000 if "nospin" in variant else 0
    config = IRRLConfig.for_task("pass", actor_head="ball", spin_free_after_samples=spin_held)
    print(train_irrl(config, run_dir, progress=False))
