"""A training run's ``policy.pt`` as an agent file, so that it is evaluated, validated and rendered
through the submission contract like any agent (``football-bench evaluate runs/x/policy.pt``).

The evaluation side loads agent files only; this module, on the algorithms side, writes the
agent file for a policy: into a temporary folder of its own with a copy of the weights, since
the sandbox shows an agent nothing but its own folder. No torch here: the agent process
imports it when it loads the file.
"""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

POLICY_SUFFIX = ".pt"
AGENT_SOURCE = '''"""A training run's policy as an agent file, written by football-bench to evaluate it."""

from pathlib import Path

from football_bench.algorithms.policy import weights_agent

Agent = weights_agent(Path(__file__).with_name("policy.pt"), name={name!r})
'''


def policy_name(path: Path) -> str:
    """A policy's agent name: its run directory's for a ``policy.pt``, else the file's stem."""
    return path.parent.name if path.name == "policy.pt" else path.stem


@contextlib.contextmanager
def agent_file(path: str | Path) -> Iterator[Path]:
    """``path`` itself for an agent file; for a policy (``.pt``) of ``football-bench train``, an agent file
    that acts with it, named after the run, removed with its folder afterwards."""
    path = Path(path)
    if path.suffix != POLICY_SUFFIX or not path.is_file():
        yield path
        return
    folder = Path(tempfile.mkdtemp(prefix="football-bench-policy-"))
    try:
        shutil.copyfile(path, folder / "policy.pt")
        agent = folder / "agent.py"
        agent.write_text(AGENT_SOURCE.format(name=policy_name(path)))
        yield agent
    finally:
        shutil.rmtree(folder, ignore_errors=True)
