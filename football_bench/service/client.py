"""The service's client: ``football-bench submit AGENT --server URL`` uploads an agent and
follows its job to the result; ``leaderboard build --from URL`` mirrors the live entries."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

from football_bench.service.board import write_entries
from football_bench.tasks import TASKS

TOKEN_ENV = "FOOTBALL_BENCH_TOKEN"
POLL_S = 1.0
TIMEOUT_S = 60.0


class ServiceError(ValueError):
    """The service could not be reached, or refused the request; the message says why."""


def read_token(token_file: Path | None) -> str:
    if token_file is not None:
        try:
            token = token_file.read_text().strip()
        except OSError as exc:
            raise ServiceError(f"--token-file {token_file}: {exc.strerror}.") from None
        if not token:
            raise ServiceError(f"--token-file {token_file} is empty; put the API token in it.")
    else:
        token = os.environ.get(TOKEN_ENV, "").strip()
    if not token:
        raise ServiceError(
            f"no API token: set {TOKEN_ENV} or pass --token-file (a maintainer makes one with "
            "`football-bench serve create-user NAME`)."
        )
    return token


def _client(server: str, token: str | None = None):
    try:
        import httpx
    except ImportError:
        raise ServiceError("talking to a service needs httpx: pip install 'football-bench[service]'.") from None

    headers = {"Authorization": f"Bearer {token}"} if token else {}
    return httpx.Client(base_url=server.rstrip("/"), headers=headers, timeout=TIMEOUT_S)


def _call(client, method: str, url: str, **kwargs: Any) -> dict[str, Any]:
    import httpx

    try:
        response = client.request(method, url, **kwargs)
    except httpx.HTTPError as exc:
        raise ServiceError(f"cannot reach {client.base_url}: {exc}") from None
    if response.is_error:
        try:
            detail = response.json().get("detail")
        except ValueError:
            detail = response.text[:200]
        raise ServiceError(f"{client.base_url} answered {response.status_code}: {detail}")
    return response.json()


def upload(client, agent: Path, task: str, name: str, description: str) -> dict[str, Any]:
    """Send the agent file; returns the new job (``id``, ``status``, ``url``)."""
    try:
        data = agent.read_bytes()
    except OSError as exc:
        raise ServiceError(f"{agent}: {exc.strerror}.") from None
    form = {"task": task, "name": name, "description": description}
    return _call(client, "POST", "/api/v1/submissions", data=form, files={"agent": (agent.name, data)})


def follow(client, job_id: str, quiet: bool = False) -> dict[str, Any]:
    """Poll the job until it is done or failed, showing its status and the evaluator's progress."""
    from tqdm import tqdm

    bar, status = None, None
    try:
        while True:
            job = _call(client, "GET", f"/api/v1/submissions/{job_id}")
            if job["status"] == "running" and not quiet:
                bar = bar or tqdm(total=100, desc=f"job {job_id[:8]} running", unit="%", file=sys.stderr)
            if bar is not None:
                bar.update(round(100 * job["progress"]) - bar.n)  # a done job's progress is 1
            if job["status"] != status:
                status = job["status"]
                if not quiet and status != "running":
                    if bar is not None:
                        bar.close()
                    print(f"job {job_id}: {status}", file=sys.stderr)
            if status in ("done", "failed"):
                return job
            time.sleep(POLL_S)
    finally:
        if bar is not None:
            bar.close()


def submit_command(
    agent: Path,
    *,
    server: str,
    task: str,
    name: str | None,
    description: str,
    token_file: Path | None,
    wait: bool,
    quiet: bool = False,
) -> int:
    """``football-bench submit AGENT --server URL``: the exit status is 1 when the job failed."""
    from football_bench.evaluation.report import format_result

    with _client(server, read_token(token_file)) as client:
        created = upload(client, agent, task, name or agent.stem, description)
        if not wait:
            print(created["id"])
            return 0
        print(f"{agent}: job {created['id']} ({client.base_url}{created['url']})", file=sys.stderr)
        job = follow(client, created["id"], quiet)
    if job["status"] == "failed":
        print(f"football-bench: error: job {job['id']} failed: {job['message']}", file=sys.stderr)
        return 1
    for doc in job["results"]:
        print(format_result(doc))
        print()
    return 0


def fetch_entries(server: str) -> list[dict[str, Any]]:
    """Every verified entry of the service's leaderboard, as signed result documents."""
    with _client(server) as client:
        return [row["doc"] for task in TASKS for row in _call(client, "GET", f"/api/v1/leaderboard/{task}")["entries"]]


def mirror(server: str, root: Path) -> list[Path]:
    """Write the service's entries into ``root/entries`` after the leaderboard's own checks
    (an entry of the same name and task is replaced: the service is its source)."""
    from football_bench import leaderboard as lb

    docs = fetch_entries(server)
    for doc in docs:
        try:
            lb.check_result(doc, root)
        except lb.SubmitError as exc:
            raise ServiceError(f"{server}: entry {doc['agent']['name']!r} for {doc['task']['id']}: {exc}") from None
    return write_entries(docs, root)
