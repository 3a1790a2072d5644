"""Which side kicks IRRL and the planner choose on Chip-v0's test states (output: kicks.txt).

1. Success on the test seed's side states (dr 1 or 3) by the ball's x in the frame mirrored to dr = 1
   (x > 0: the ball is on the wall's far side from the edge it must pass), from the committed
   result files of IRRL, the planner and the reward planner.
2. Every 8th of those states with x < 10: the kick of the IRRL reference agent and of the planner
   (speed, elevation, heading off the line to the goal centre, spin, all in the mirrored frame),
   each flown 64 times (success, mean reward).

Run from the repository root (about a minute on one core: the planner plans 62 states).
"""

from __future__ import annotations

import itertools
import json

import numpy as np

from football_bench.evaluation.contract import load_agent, task_spec
from football_bench.evaluation.protocol import N_TEST, PUBLIC
from football_bench.tasks import action_to_kick, get_task

task = get_task("chip")
states = task.sample_states(PUBLIC.streams(task)["test_states"], N_TEST)
side = states[:, 3] != 2
mirror = np.where(states[:, 3] == 3, -1.0, 1.0)
x = states[:, 0] * mirror

print("1. success on the side states by x (mirrored to dr = 1), test seed")
edges = np.linspace(-20, 20, 9)
bins = [side & (x >= a) & (x < b) for a, b in itertools.pairwise(edges)]
print("  x from      " + " ".join(f"{a:6.0f}" for a in edges[:-1]))
print("  states      " + " ".join(f"{b.sum():6d}" for b in bins))
for name in ("irrl", "planner", "planner-reward"):
    success = np.array(json.load(open(f"results/{name}.chip.json"))["per_state"]["test"]["success"]).ravel()
    print(f"  {name:11s} " + " ".join(f"{success[b].mean():6.2f}" for b in bins))


def describe(s: np.ndarray, a: np.ndarray) -> np.ndarray:
    m = np.where(s[:, 3] == 3, -1.0, 1.0)
    v, w = action_to_kick(a)
    v, w = v * np.c_[m, np.ones_like(m), np.ones_like(m)], w * np.c_[np.ones_like(m), m, m]
    goal = np.degrees(np.arctan2(-s[:, 1], -s[:, 0] * m))
    speed = np.linalg.norm(v, axis=1)
    elevation = np.degrees(np.arcsin(v[:, 2] / speed))
    heading = np.degrees(np.arctan2(v[:, 1], v[:, 0])) - goal
    return np.c_[s[:, 0] * m, speed, elevation, heading, w]


chosen = np.where(side & (x < 10))[0]
chosen = chosen[np.argsort(x[chosen])][::8]
spec = task_spec(task)
agents = {name: load_agent(f"agents/{name}.py", spec).agent for name in ("irrl_chip", "planner")}
print("2. kicks on every 8th side state with x < 10 (mirrored frame), 64 flights each")
for name, agent in agents.items():
    actions = agent.act(states[chosen])
    out, _ = task.fly(states[chosen], actions, np.random.default_rng(3), 64)
    print(name)
    for row, ok, reward in zip(describe(states[chosen], actions), out.success.mean(1), out.reward.mean(1), strict=True):
        x0, speed, elevation, heading, wx, wy, wz = row
        print(
            f"  x {x0:6.1f}  speed {speed:5.1f} m/s  elevation {elevation:5.1f}  heading {heading:+6.1f} deg"
            f"  spin {wx:6.1f} {wy:6.1f} {wz:6.1f} rad/s  success {ok:.2f}  reward {reward:.2f}"
        )
