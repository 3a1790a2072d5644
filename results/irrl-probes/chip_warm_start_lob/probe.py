"""Diagnostic, not a training setting: does IRRL stay in, and refine, the slow curled-lob family of side
kicks that the planner uses, if its actor starts there?

The actor is first fitted (MSE, 3,000 Adam steps) to a hand-made kick: side states (dr 1, 3) a 22 m/s
curl at 26 degrees, aimed 21 degrees off the line to the goal centre towards the required side, with
full sidespin; dr 2 the heuristic's lob. Then IRRL (Chip-v0's config, SEED 0 unless given, no uniform warm-up)
trains from it for 300k states; with FROZEN_STATES the actor is held for that many states first, so
that the critic learns the prior's neighbourhood before the actor follows it. Prints validation Re
every 20k states.

    python results/irrl-probes/chip_warm_start_lob/probe.py NOISE_START OUT_DIR [SEED [FROZEN_STATES]]

With the environment variable PRIOR=heuristic the actor is fitted to the heuristic agent's kicks
(agents/heuristic.py: no spin, side kicks straight past the edge at 15 degrees) instead.
"""

import importlib.util
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

from football_bench.algorithms.irrl import IRRL, IRRLConfig
from football_bench.algorithms.problem import TaskProblem
from football_bench.algorithms.train import validate
from football_bench.tasks import kick_to_action

ROOT = Path(__file__).resolve().parents[3]
spec = importlib.util.spec_from_file_location("heuristic", ROOT / "agents" / "heuristic.py")
heuristic = importlib.util.module_from_spec(spec)
spec.loader.exec_module(heuristic)


def lob_prior(s: np.ndarray, speed: float = 22.0, el: float = 26.0, az_off: float = 21.0) -> np.ndarray:
    m = np.where(s[:, 3] == 3, -1.0, 1.0)
    az = np.radians(np.degrees(np.arctan2(-s[:, 1], -s[:, 0])) + m * az_off)
    e = np.radians(el)
    v = speed * np.c_[np.cos(e) * np.cos(az), np.cos(e) * np.sin(az), np.full(len(s), np.sin(e))]
    w = np.c_[np.zeros(len(s)), np.zeros(len(s)), -m * 62.0]
    vel = heuristic.chip_kicks(s)
    straight = kick_to_action(vel, np.zeros_like(vel))
    if os.environ.get("PRIOR") == "heuristic":
        return straight
    return np.where((s[:, 3] == 2)[:, None], straight, kick_to_action(v, w))


def main(noise_start: float, out: Path, seed: int = 0, frozen_states: int = 0) -> None:
    torch.set_num_threads(1)
    config = IRRLConfig.for_task("chip", warmup_samples=0, noise_start=noise_start, seed=seed)
    problem = TaskProblem("chip")
    learner = IRRL(config, problem)
    rng = np.random.default_rng(123)
    opt = torch.optim.Adam(learner.actor.parameters(), lr=1e-3)
    for _ in range(3000):
        s = problem.sample_states(rng, 256)
        loss = ((learner.actor(torch.as_tensor(s, dtype=torch.float32)) - torch.as_tensor(lob_prior(s))) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    actor_step = learner._actor_step
    learner._actor_step = lambda held: actor_step(held) if learner.samples >= frozen_states else 0.0
    rows, start = [], time.perf_counter()
    val = validate(learner.act, problem, config.n_validation_states, config.validation_seed)
    print(f"fitted to the prior: BC loss {loss.item():.4f}, validation Re {val[0]:.3f}")
    rows.append({"samples": 0, "val_re": val[0], "val_reward": val[1], "wall_time_s": 0.0})
    next_eval = 20_000
    while learner.samples < config.total_samples:
        learner.iteration()
        if learner.samples >= next_eval or learner.samples >= config.total_samples:
            val = validate(learner.act, problem, config.n_validation_states, config.validation_seed)
            wall = time.perf_counter() - start
            rows.append({"samples": learner.samples, "val_re": val[0], "val_reward": val[1], "wall_time_s": wall})
            print(f"{learner.samples:7d} states {wall:4.0f} s  validation Re {val[0]:.3f}  reward {val[1]:.3f}")
            next_eval += 20_000
    out.mkdir(parents=True, exist_ok=True)
    (out / "curve.json").write_text(json.dumps(rows, indent=1) + "\n")
    torch.save(learner.policy_weights(), out / "policy.pt")


if __name__ == "__main__":
    sys.stdout.reconfigure(line_buffering=True)
    args = sys.argv[1:]
    main(float(args[0]), Path(args[1]), *(int(a) for a in args[2:4]))
