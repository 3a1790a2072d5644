"""The planner with slow curled starts added, against the planner as committed and the held warm
start's seed-0 actor, on every fourth of Chip-v0's 483 test side states with x < 10 (mirrored to
dr = 1), 64 flights each (output: planner_starts.txt; about 80 s per planner on one core).

    python results/irrl-probes/chip_warm_start_lob/planner_starts.py committed|slow|held
"""

import importlib.util
import sys
import time
from pathlib import Path

import numpy as np

from football_bench.evaluation.contract import load_agent, task_spec
from football_bench.evaluation.protocol import N_TEST, PUBLIC
from football_bench.tasks import get_task

task = get_task("chip")
states = task.sample_states(PUBLIC.streams(task)["test_states"], N_TEST)
x = states[:, 0] * np.where(states[:, 3] == 3, -1.0, 1.0)
chosen = states[(states[:, 3] != 2) & (x < 10)][::4]
which = sys.argv[1]
start = time.perf_counter()
if which == "held":
    agent = load_agent(Path(__file__).with_name("policy_held_seed0.pt"), task_spec(task)).agent
else:
    spec = importlib.util.spec_from_file_location("planner", "agents/planner.py")
    planner = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(planner)
    if which == "slow":
        planner.CURLS = [(el, v, tilt) for el in (10.0, 20.0, 28.0) for v in (21.0, 25.0, 28.0) for tilt in (0.0, 30.0)]
    agent = planner.Agent(task_spec(task))
actions = agent.act(chosen)
out, _ = task.fly(chosen, actions, np.random.default_rng(3), 64)
print(f"{which}: {len(chosen)} states, {time.perf_counter() - start:.0f} s, success {out.success.mean():.3f}")
