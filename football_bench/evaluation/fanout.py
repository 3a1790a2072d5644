"""A slow agent's ``act`` fanned out over Ray (``evaluate --backend ray``): its batches spread over
agent processes on the cluster's workers.

Each Ray actor holds one :class:`~football_bench.evaluation.sandbox.AgentProcess` of the agent file,
under the same isolation and limits as a local evaluation: the sandbox is made on the worker's
machine, and an isolation it cannot give is an error there, never a weaker one. The evaluator
keeps every seed, state generator and flight here; the workers receive the agent's spec, the
seed of ``reset`` and batches of observations, what an agent process receives anyway. Every
batch is the one a single process would act on, so an agent deterministic in its batch gives
the same per-state outcomes as in one process.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from football_bench.evaluation.contract import AgentError, TaskSpec
from football_bench.evaluation.limits import Limits
from football_bench.evaluation.sandbox import AgentProcess


class _Actor:
    """A Ray actor: one agent process, started on the worker, reset and acting on request."""

    def __init__(self, path: str, spec: TaskSpec, limits: Limits, isolation: str, secrets: list[str], where: str):
        self.args = path, spec, limits, isolation, secrets, where

    def hello(self) -> tuple[str, str, int | None]:
        """Start the agent process; its failure is raised from here, an :class:`AgentError` like a local one's."""
        path, spec, limits, isolation, secrets, where = self.args
        if not Path(path).is_file():
            raise AgentError(
                f"{where}: not found on this Ray node; the agent's folder must be at the same path on every node "
                "(a shared file system)."
            )
        self.agent = AgentProcess(path, spec, limits=limits, isolation=isolation, secrets=secrets, where=where)
        self.agent.start()
        return self.agent.name, self.agent.category, self.agent.training_samples

    def reset(self, seed: int) -> None:
        self.agent.reset(seed)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.agent.act(obs)


class FannedAgent(AgentProcess):
    """An agent file acting in ``workers`` agent processes on Ray (default: one per CPU of the cluster):
    :class:`AgentProcess`'s interface, and ``act_batches``, which acts on many batches at once."""

    def __init__(
        self,
        path: str | Path,
        spec: TaskSpec,
        *,
        address: str | None = None,
        workers: int | None = None,
        secrets: Iterable[str | Path | None] = (),
        **options: Any,
    ) -> None:
        secrets = tuple(secrets)
        super().__init__(path, spec, secrets=secrets, **options)  # the isolation resolved here: the workers' too
        self._given_secrets = [str(p) for p in secrets if p is not None]
        self._address, self._workers = address, workers
        self._stack = contextlib.ExitStack()
        self._actors: list[Any] = []

    def _start(self) -> None:
        from football_bench.cluster import connected, worker_count

        self._ray = ray = self._stack.enter_context(connected(self._address))
        n = worker_count(ray, self._workers)
        actor = ray.remote(num_cpus=1, max_restarts=0)(_Actor)
        args = (str(self.path.resolve()), self.spec, self.limits, self.isolation, self._given_secrets, self.where)
        self._actors = [actor.remote(*args) for _ in range(n)]
        self.name, self.category, self.training_samples = self._get([a.hello.remote() for a in self._actors])[0]

    def _get(self, refs: list[Any]) -> list[Any]:
        """The replies; the agent's own failure on a worker is raised here as the same :class:`AgentError`."""
        try:
            return self._ray.get(refs)
        except self._ray.exceptions.RayTaskError as exc:
            if isinstance(exc.cause, AgentError):
                raise AgentError(str(exc.cause)) from None
            raise

    def reset(self, seed: int) -> None:
        self._get([a.reset.remote(seed) for a in self._actors])

    def act(self, obs: np.ndarray) -> np.ndarray:
        return next(self.act_batches([obs]))

    def act_batches(self, batches: list[np.ndarray]) -> Iterator[np.ndarray]:
        """The actions of every batch, in order, each batch acted on by one of the workers' agents."""
        refs = [self._actors[i % len(self._actors)].act.remote(b) for i, b in enumerate(batches)]
        for ref in refs:
            yield self._get([ref])[0]

    def close(self) -> None:
        for a in self._actors:
            with contextlib.suppress(Exception):
                self._ray.kill(a)
        self._actors = []
        self._stack.close()
        super().close()
