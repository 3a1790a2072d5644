"""Why a trained IRRL run falls short of the model-based ceiling: its kicks against the planner's.

On validation states (the run's validation seed, never the test seed) three kicks per state are
each flown ``flights`` times with fresh physical parameters: the run's actor's, the planner's that
maximizes the success rate (``agents/planner.py``) and the planner's that maximizes the expected
reward (``agents/planner_reward.py``). For each: success rate, mean reward, mean unit time cost
and the run's critic's Q. Then the profile on the straight line in action space from the actor's
kick to the reward-maximizing one. A dip in the true reward along that line means the actor sits
in another local optimum of the reward; Q far below the true reward means the critic has not
learnt that region (a smooth fit of a sharp peak, or too little data there). Last, each kick
under a small action error (Gaussian, std ``JITTER`` on every normalized entry): an optimum whose
reward falls below the actor's under an error a trained network makes is one a learner with
that error rightly avoids.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from football_bench.algorithms.irrl import IRRLConfig
from football_bench.algorithms.networks import Critic
from football_bench.algorithms.policy import policy_agent
from football_bench.algorithms.train import load_checkpoint, validation_rngs
from football_bench.constants import AGENTS_DIR
from football_bench.evaluation.contract import load_agent, task_spec
from football_bench.tasks import action_to_kick, get_task, mirror_actions

PLANNERS = {"planner (success)": "planner.py", "planner (reward)": "planner_reward.py"}
LINE_POINTS = 11
JITTER = (0.0025, 0.005, 0.01, 0.02)


def _critic(run_dir: Path, config: IRRLConfig, obs_low: np.ndarray, obs_high: np.ndarray) -> Critic:
    checkpoint = run_dir / "checkpoint.pt"
    if not checkpoint.is_file():
        raise ValueError(
            f"{run_dir} has no checkpoint.pt: diagnose needs the critic of a local IRRL run "
            "(checkpoints are not in git; train one with `football-bench train irrl`)."
        )
    critic = Critic(obs_low, obs_high, tuple(config.hidden))
    critic.load_state_dict(load_checkpoint(checkpoint)["learner"]["critic"])
    return critic.eval()


def _run_config(run_dir: Path) -> IRRLConfig:
    path = run_dir / "config.json"
    if not path.is_file():
        raise ValueError(f"{run_dir} is not a training run directory (no config.json).")
    saved = json.loads(path.read_text())
    if "algorithm" in saved:
        raise ValueError(f"{run_dir} is a {saved['algorithm']} run; diagnose reads IRRL runs (actor and critic).")
    return IRRLConfig.from_dict(saved, str(path))


def _kick_shape(actions: np.ndarray) -> dict[str, float]:
    """Mean take-off speed [m/s], elevation [deg] and spin [rad/s] of the kicks."""
    vel, spin = action_to_kick(actions)
    speed = np.linalg.norm(vel, axis=1)
    elevation = np.degrees(np.arcsin(vel[:, 2] / np.maximum(speed, 1e-9)))
    return {
        "speed_mps": float(speed.mean()),
        "elevation_deg": float(elevation.mean()),
        "spin_radps": float(np.linalg.norm(spin, axis=1).mean()),
    }


def diagnose(run_dir: str | Path, n_states: int = 60, flights: int = 200, seed: int = 0) -> dict[str, Any]:
    """The comparison described in the module docstring, as a JSON-ready dict."""
    run_dir = Path(run_dir)
    config = _run_config(run_dir)
    task = get_task(config.task)
    spec = task_spec(task)
    critic = _critic(run_dir, config, task.obs_low, task.obs_high)
    states = task.sample_states(validation_rngs(config.validation_seed)[0], n_states)
    actions = {"actor": policy_agent(run_dir / "policy.pt", spec).act(states)}
    for label, file in PLANNERS.items():
        actions[label] = load_agent(AGENTS_DIR / file, spec).agent.act(states)

    # The critic of a mirror run rates the folded states' kicks.
    seen, mirrored = task.fold(states) if config.mirror else (states, np.zeros(len(states), dtype=bool))

    def fly(a: np.ndarray) -> dict[str, float]:
        # The same parameter draws for every kick: differences are the kicks', not the draws'.
        outcome, _ = task.fly(states, a, np.random.default_rng(seed), repeats=flights)
        with torch.no_grad():
            q = critic(
                torch.as_tensor(seen, dtype=torch.float32),
                torch.as_tensor(mirror_actions(a, mirrored), dtype=torch.float32),
            )
        return {
            "success": float(outcome.success.mean()),
            "reward": float(outcome.reward.mean()),
            "t_s_spm": float(outcome.t_s_spm.mean()),
            "critic_q": float(q.mean()),
            "states_below_90pct": int((outcome.success.mean(axis=1) < 0.9).sum()),
            **_kick_shape(a),
        }

    kicks = {label: fly(a) for label, a in actions.items()}
    error = np.random.default_rng(seed + 1).normal(size=actions["actor"].shape)  # one error draw for all
    jitter = {
        label: [{"std": std, **fly(np.clip(a + std * error, -1.0, 1.0).astype(np.float32))} for std in (0.0, *JITTER)]
        for label, a in actions.items()
    }
    start, end = actions["actor"], actions["planner (reward)"]
    inner = np.linspace(0.0, 1.0, LINE_POINTS)[1:-1]  # the ends are the two kicks, flown above
    return {
        "run": str(run_dir),
        "task": task.id,
        "states": n_states,
        "flights_per_kick": flights,
        "validation_seed": config.validation_seed,
        "kicks": kicks,
        "line": [
            {"lambda": 0.0, **kicks["actor"]},
            *({"lambda": float(lam), **fly(((1 - lam) * start + lam * end).astype(np.float32))} for lam in inner),
            {"lambda": 1.0, **kicks["planner (reward)"]},
        ],
        "jitter": jitter,
    }


def format_diagnosis(doc: dict[str, Any]) -> str:
    lines = [
        f"{doc['task']}: {doc['run']}, {doc['states']} validation states x {doc['flights_per_kick']} flights per kick",
        f"{'kick':<20} {'success':>8} {'reward':>8} {'critic Q':>9} {'t_s [s/m]':>10} {'states < 90 %':>14}"
        f" {'speed [m/s]':>12} {'elevation':>10} {'spin [rad/s]':>13}",
    ]
    for label, k in doc["kicks"].items():
        lines.append(
            f"{label:<20} {100 * k['success']:7.1f}% {k['reward']:8.4f} {k['critic_q']:9.4f} "
            f"{k['t_s_spm']:10.4f} {k['states_below_90pct']:14d} {k['speed_mps']:12.1f} "
            f"{k['elevation_deg']:9.1f}° {k['spin_radps']:13.1f}"
        )
    lines.append("line from the actor's kick (0) to the reward-maximizing planner's (1):")
    for p in doc["line"]:
        lines.append(
            f"  {p['lambda']:.1f}  reward {p['reward']:.4f}  critic Q {p['critic_q']:.4f}  "
            f"success {100 * p['success']:5.1f}%  t_s {p['t_s_spm']:.4f}"
        )
    lines.append("each kick under an action error of std (normalized units): mean reward / success")
    for label, rows in doc["jitter"].items():
        cells = "  ".join(f"{r['std']:.4f}: {r['reward']:.4f} / {100 * r['success']:5.1f}%" for r in rows)
        lines.append(f"  {label:<18} {cells}")
    return "\n".join(lines)


def plot_diagnosis(doc: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lam = [p["lambda"] for p in doc["line"]]
    fig, ((top, err_top), (bottom, err_bottom)) = plt.subplots(2, 2, figsize=(12, 6), sharex="col")
    top.plot(lam, [p["reward"] for p in doc["line"]], marker="o", label="true mean reward")
    top.plot(lam, [p["critic_q"] for p in doc["line"]], marker="s", label="critic Q")
    top.set_ylabel("reward")
    top.legend()
    bottom.plot(lam, [100 * p["success"] for p in doc["line"]], marker="o", color="C2")
    bottom.set_ylabel("success rate [%]")
    bottom.set_xlabel("0: the actor's kick  ->  1: the reward-maximizing planner's kick")
    top.set_title(f"{doc['task']}: {Path(doc['run']).name}, {doc['states']} validation states")
    for label, rows in doc["jitter"].items():
        std = [r["std"] for r in rows]
        err_top.plot(std, [r["reward"] for r in rows], marker="o", label=label)
        err_bottom.plot(std, [100 * r["success"] for r in rows], marker="o", label=label)
    err_top.set_title("each kick under an action error")
    err_top.legend()
    err_bottom.set_xlabel("action error, std per normalized entry")
    for ax in (top, bottom, err_top, err_bottom):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
