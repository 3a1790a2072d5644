"""Frames per second of kick renders at 640x480 (off-screen EGL; on a machine without a GPU,
Mesa's software rasterizer), for each task and camera; and the seconds of a gymnasium
``render_mode="rgb_array"`` call after a kick, the first (it draws) and again (drawn once per kick).

    .venv/bin/python benchmarks/bench_render.py

Target: >= 10 frames per second at 640x480 with software EGL on the 2-core reference machine.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from football_bench.evaluation import load_agent, task_spec
from football_bench.kicks import HeuristicAgent
from football_bench.render import CAMERAS, SceneRenderer, kick_clip, kicks_from_outcome
from football_bench.tasks import TASKS, action_to_kick, get_task


def gl_vendor() -> str:
    try:
        from OpenGL import GL

        return f"{GL.glGetString(GL.GL_VENDOR).decode()} / {GL.glGetString(GL.GL_RENDERER).decode()}"
    except Exception:
        return "unknown"


def main() -> None:
    agent_file = Path(__file__).resolve().parent.parent / "agents" / "heuristic.py"
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}")
    rows = []
    for name in ("pass", "chip"):
        task = get_task(name)
        agent = load_agent(agent_file, task_spec(task)).agent
        rng = np.random.default_rng(0)
        states = task.sample_states(rng, 1)
        actions = agent.act(states.astype(np.float32))
        outcome, flights = task.fly(states, actions, rng, engine="mujoco", record=True)
        (kick,) = kicks_from_outcome(task, states, action_to_kick(actions)[1], outcome, flights.trajectories, "bench")
        renderer = SceneRenderer(task, 640, 480)
        if not rows:
            print(f"GL: {gl_vendor()}")
        kick_clip(renderer, kick)  # warm up
        for camera in CAMERAS:
            start = time.perf_counter()
            frames = kick_clip(renderer, kick, camera)
            rows.append((task.id, camera, len(frames) / (time.perf_counter() - start)))
        renderer.close()
    print(f"{'task':<9}{'camera':<8}{'frames/s':>10}   (640x480, overlay and trail included)")
    for task_id, camera, fps in rows:
        print(f"{task_id:<9}{camera:<8}{fps:10.1f}")
    print("target: >= 10 frames/s")
    print(f"\n{'task':<9}{'first render() after a kick [s]':>34}{'again [s]':>11}")
    for task in TASKS.values():
        env = gym.make(f"football_bench/{task.id}", render_mode="rgb_array")
        obs, _ = env.reset(seed=0)
        env.render()  # the scene's renderer opens once per process
        env.step(HeuristicAgent(task_spec(task)).act(obs[None])[0])
        first = _seconds(env.render)
        again = min(_seconds(env.render) for _ in range(3))
        print(f"{task.id:<9}{first:34.3f}{again:11.5f}")


def _seconds(call: Callable[[], object]) -> float:
    start = time.perf_counter()
    call()
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
