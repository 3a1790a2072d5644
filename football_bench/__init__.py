"""football-bench: a MuJoCo football-kick benchmark for immediate-return reinforcement learning.

Importing the package registers the gymnasium id ``football_bench/<Task.id>`` of every task
(``football_bench.tasks.TASKS``) when gymnasium is installed.
"""

from __future__ import annotations

import os

if not os.environ.get("DISPLAY"):
    # Headless: MuJoCo picks its GL backend at import, so choose off-screen EGL before that.
    os.environ.setdefault("MUJOCO_GL", "egl")

from football_bench.version import BENCHMARK_VERSION, __version__

try:
    from football_bench.envs import register_envs
except ImportError:  # gymnasium is an optional dependency (the "rl" extra)
    pass
else:
    register_envs()


def evaluate(agent, task, **kwargs):
    """Evaluate an in-memory agent under SPEC §7; see :func:`football_bench.evaluation.evaluate`."""
    from football_bench.evaluation import evaluate as _evaluate

    return _evaluate(agent, task, **kwargs)


__all__ = ["BENCHMARK_VERSION", "__version__", "evaluate"]
