"""Which family of side kicks an agent uses on Chip-v0's test side states with x < 10 (mirrored to
dr = 1): the share of slow kicks (under 24 m/s), success of each family and the mean reward of the
misses, 32 flights per state (output: families.txt; the planner on every other state).

    python results/irrl-probes/chip_warm_start_lob/families.py AGENT_OR_POLICY ...
"""

import sys

import numpy as np

from football_bench.evaluation.contract import load_agent, task_spec
from football_bench.evaluation.protocol import N_TEST, PUBLIC
from football_bench.tasks import action_to_kick, get_task

task = get_task("chip")
states = task.sample_states(PUBLIC.streams(task)["test_states"], N_TEST)
x = states[:, 0] * np.where(states[:, 3] == 3, -1.0, 1.0)
chosen = states[(states[:, 3] != 2) & (x < 10)]
for path in sys.argv[1:]:
    s = chosen[::2] if "planner" in path else chosen
    actions = load_agent(path, task_spec(task)).agent.act(s).astype(float)
    v, _ = action_to_kick(actions)
    speed = np.linalg.norm(v, axis=1)
    out, _ = task.fly(s, actions, np.random.default_rng(3), 32)
    slow, hit = speed < 24.0, out.success

    def mean(a: np.ndarray) -> str:
        return f"{a.mean():.3f}" if a.size else "  -  "

    print(
        f"{path}: {len(s)} states, slow share {slow.mean():.2f}, success {hit.mean():.3f} "
        f"(slow {mean(hit[slow])}, fast {mean(hit[~slow])}), reward of misses "
        f"(slow {mean(out.reward[slow][~hit[slow]])}, fast {mean(out.reward[~slow][~hit[~slow]])})"
    )
