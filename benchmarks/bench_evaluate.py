"""End-to-end time of ``football-bench evaluate`` for a small torch MLP agent, CLI start-up
included: 1,000 test flights, the reliability flights and R_r@50 (10,000 flights) per task.

    .venv/bin/python benchmarks/bench_evaluate.py

Target: <= 10 s per task on the 2-core reference machine.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

MLP_AGENT = textwrap.dedent(
    """
    import numpy as np
    import torch

    class Agent:
        name = "mlp-untrained"

        def __init__(self, spec):
            torch.manual_seed(0)
            n = spec.obs_low.shape[0]
            self.net = torch.nn.Sequential(
                torch.nn.Linear(n, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU(),
                torch.nn.Linear(256, 6), torch.nn.Tanh(),
            )

        @torch.no_grad()
        def act(self, obs):
            return self.net(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    """
)


def main() -> None:
    exe = Path(sys.executable).with_name("football-bench")
    with tempfile.TemporaryDirectory() as tmp:
        agent = Path(tmp) / "mlp.py"
        agent.write_text(MLP_AGENT)
        print(f"{'task':<8}{'wall time [s]':>16}   (football-bench evaluate, new process, small MLP agent)")
        for task in ("pass", "chip"):
            start = time.perf_counter()
            subprocess.run(
                [str(exe), "evaluate", str(agent), "--task", task, "--out", str(Path(tmp) / f"{task}.json"), "--quiet"],
                check=True,
                capture_output=True,
            )
            print(f"{task:<8}{time.perf_counter() - start:16.2f}")
    print("target: <= 10 s per task")


if __name__ == "__main__":
    main()
