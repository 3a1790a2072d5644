"""Why IRRL's Chip-v0 reference agent misses side kicks that the planner scores (output: probe.txt).

1. On the R_r@50 states where the planner scores > 30 % and IRRL < 10 %: both kicks flown 200
   times (success, mean reward) next to the seed-0 critic's Q of each.
2. The true reward and Q on the straight line in action space from IRRL's kick to the
   reward planner's, and how many replay rows lie near the planner's kick.
3. An act-time search over the learned critic (no simulator): the best-rated of many kicks
   around the actor's, scored on 1,000 validation-seed states x 8 flights.
4. The planner with more search, on the 32 side states (dr = 1 or 3) of R_r@50.

Run from the repository root; it needs the local checkpoint of
``results/reproduce-full/runs/irrl-chip-seed0`` (checkpoints are not committed).
"""

from __future__ import annotations

import importlib.util
import json
import time

import numpy as np
import torch

from football_bench.algorithms.irrl import IRRL, IRRLConfig
from football_bench.algorithms.problem import TaskProblem
from football_bench.evaluation.contract import load_agent, task_spec
from football_bench.tasks import action_to_kick, kick_to_action

RUN = "results/reproduce-full/runs/irrl-chip-seed0"
torch.set_num_threads(1)
problem = TaskProblem("chip")
task, spec = problem.task, task_spec(problem.task)
saved = torch.load(f"{RUN}/checkpoint.pt", weights_only=False)
learner = IRRL(IRRLConfig(**saved["config"]), problem)
learner.load_state_dict(saved["learner"])


def q_of(states: np.ndarray, actions: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        s, a = (torch.as_tensor(x, dtype=torch.float32) for x in (states, actions))
        return learner.critic(s, a).numpy()


def fly(states: np.ndarray, actions: np.ndarray, flights: int = 200):
    return task.fly(states, np.asarray(actions, np.float32), np.random.default_rng(0), repeats=flights)[0]


planner_doc = json.load(open("results/planner.chip.json"))
r50 = np.array(planner_doc["per_state"]["r50"]["states"])
planner_rates = np.array(planner_doc["metrics"]["R_r50"]["rates"])
irrl_rates = np.array(json.load(open("results/irrl.chip.json"))["metrics"]["R_r50"]["rates"])
missed = np.flatnonzero((planner_rates > 0.3) & (irrl_rates < 0.1))
states = r50[missed]
kicks = {
    "irrl": load_agent("agents/irrl_chip.py", spec).agent.act(states),
    "planner-reward": load_agent("agents/planner_reward.py", spec).agent.act(states),
}
print("1. states the planner scores and IRRL misses")
for label, actions in kicks.items():
    out, q = fly(states, actions), q_of(states, actions)
    vel, spin = action_to_kick(actions)
    print(label)
    for j, i in enumerate(missed):
        print(
            f"  state {i:2d} dr {states[j, 3]:.0f} x0 {states[j, 0]:6.1f}  success {out.success[j].mean():.3f}"
            f"  reward {out.reward[j].mean():.3f}  Q {q[j]:.3f}  v {np.round(vel[j], 1)}  w {np.round(spin[j])}"
        )

print("2. the line from IRRL's kick to the reward planner's")
replay = saved["learner"]["replay"]
span = np.where(task.obs_high > task.obs_low, task.obs_high - task.obs_low, 1.0)
lam = np.linspace(0.0, 1.0, 11)
for j in (1, 6):
    start, end = kicks["irrl"][j], kicks["planner-reward"][j]
    line = start + lam[:, None] * (end - start)
    line_states = np.repeat(states[j : j + 1], len(lam), axis=0)
    out, q = fly(line_states, line), q_of(line_states, line)
    print(f"  state {missed[j]}: distance {np.linalg.norm(end - start):.3f}")
    for x, r, s, qq in zip(lam, out.reward.mean(1), out.success.mean(1), q, strict=True):
        print(f"    lambda {x:.1f}  reward {r:.3f}  success {s:.3f}  Q {qq:.3f}")
    near = np.linalg.norm(2.0 * (replay["s"] - states[j]) / span, axis=1) < 0.2
    dist = np.linalg.norm(replay["a"][near] - end, axis=1)
    print(f"    replay rows at states within 0.2: {near.sum()}, kicks near the planner's: {(dist < 0.2).sum()}")

print("3. act-time search over the learned critic (1,000 validation-seed states x 8 flights)")
val_states = problem.sample_states(np.random.default_rng(123), 1000)
mu = torch.as_tensor(learner.act(val_states))
obs = torch.as_tensor(val_states, dtype=torch.float32)


def val_success(actions: np.ndarray) -> float:
    return float(problem.score(val_states, actions, np.random.default_rng(7), 8)[1].mean())


print(f"  actor: {100 * val_success(mu.numpy()):.1f} %")
generator = torch.Generator().manual_seed(0)
for n, std, uniform in [(256, 0.1, 0), (256, 0.3, 0), (1024, 0.3, 256), (2048, 0.0, 2048)]:
    parts = [mu[:, None]]
    if n > uniform:
        parts.append(mu[:, None] + std * torch.randn(len(mu), n - uniform, 6, generator=generator))
    if uniform:
        parts.append(2.0 * torch.rand(len(mu), uniform, 6, generator=generator) - 1.0)
    cands = torch.cat(parts, 1).clamp(-1.0, 1.0)
    cands = torch.as_tensor(kick_to_action(*action_to_kick(cands.reshape(-1, 6).numpy())), dtype=torch.float32)
    cands = cands.reshape(len(mu), -1, 6)
    with torch.no_grad():
        q = learner.critic(obs[:, None].expand(-1, cands.shape[1], -1), cands)
    best = cands[torch.arange(len(mu)), q.argmax(1)].numpy()
    print(f"  {n} kicks (std {std}, {uniform} uniform): {100 * val_success(best):.1f} %")

print("4. the planner with more search, side states of R_r@50")
side = r50[r50[:, 3] != 2]
searches = {
    "as committed": {},
    "6 restarts, 2048-candidate screen": {"RESTARTS": 6, "SCREEN": (2048, 8)},
    "6 restarts, longer cross-entropy": {"RESTARTS": 6, "REFINE": [(64, 8)] * 3 + [(64, 24)] * 6},
}
for label, settings in searches.items():
    module_spec = importlib.util.spec_from_file_location("planner_probe", "agents/planner.py")
    planner = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(planner)
    for name, value in settings.items():
        setattr(planner, name, value)
    t = time.perf_counter()
    out = fly(side, planner.Agent(spec).act(side))
    print(f"  {label}: {100 * out.success.mean():.1f} % ({len(side)} states x 200), {time.perf_counter() - t:.0f} s")
