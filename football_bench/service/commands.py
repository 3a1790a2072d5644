"""The command line of the service: ``serve`` (the server, ``serve worker``, ``serve
create-user``) and the ``--server`` options of ``submit``. Only argparse at import: the
service's dependencies load when a command runs."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from pathlib import Path

from football_bench.cluster import add_backend_options, check_backend, connected, run_child, worker_count
from football_bench.constants import REPO_ROOT
from football_bench.evaluation.limits import add_agent_process_options, limits_from_args
from football_bench.tasks import TASKS, known_tasks, task_name

DEFAULT_DATA = Path("service-data")
DATABASE_ENV = "FOOTBALL_BENCH_DATABASE"
SIGNING_KEY_ENV = "FOOTBALL_BENCH_SIGNING_KEY_FILE"


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        type=Path,
        default=DEFAULT_DATA,
        help=f"the service's folder: SQLite database, jobs' files (default {DEFAULT_DATA})",
    )
    parser.add_argument(
        "--leaderboard",
        type=Path,
        default=REPO_ROOT / "leaderboard",
        help="the leaderboard folder whose registered seed fingerprint and public key the service signs for "
        "(default: the repository's)",
    )
    parser.add_argument(
        "--database",
        default=os.environ.get(DATABASE_ENV),
        help=f"a postgresql://user:password@host/db URL for a cluster (default: SQLite in --data; env {DATABASE_ENV})",
    )


def _worker_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--hidden-seed-file", type=Path, help="the hidden seed (or FOOTBALL_BENCH_HIDDEN_SEED[_FILE])")
    parser.add_argument(
        "--signing-key",
        type=Path,
        default=os.environ.get(SIGNING_KEY_ENV),
        help=f"the verifier's Ed25519 key (default: beside the hidden seed's file; env {SIGNING_KEY_ENV})",
    )
    parser.add_argument(
        "--allow-unsandboxed", action="store_true", help="evaluate without bubblewrap where it cannot run (weaker)"
    )
    parser.add_argument(
        "--lease", type=float, default=60.0, help="seconds a claimed job stays a worker's without news (default 60)"
    )
    parser.add_argument("--max-attempts", type=int, default=3, help="claims of a job before it fails (default 3)")
    parser.add_argument(
        "--nice",
        type=int,
        default=10,
        help="the worker's niceness: evaluations yield the CPU to the server (default 10)",
    )
    add_agent_process_options(parser)


def add_serve_parser(sub: argparse._SubParsersAction) -> None:
    serve = sub.add_parser("serve", help="the submission service: HTTP API, job queue, workers, live leaderboard")
    _common(serve)
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1, this machine)")
    serve.add_argument("--port", type=int, default=8000, help="port to listen on (default 8000)")
    serve.add_argument("--workers", type=int, default=1, help="worker processes started beside the server (default 1)")
    serve.add_argument("--max-upload-mb", type=float, default=16.0, help="largest upload (default 16)")
    serve.add_argument("--daily-limit", type=int, default=20, help="submissions per user in 24 hours (default 20)")
    serve.add_argument("--access-log", action="store_true", help="log every request")
    _worker_options(serve)
    serve.set_defaults(run=_serve)
    actions = serve.add_subparsers(dest="serve_action")
    worker = actions.add_parser("worker", help="a worker: evaluates queued jobs (run one per core, on any machine)")
    _common(worker)
    _worker_options(worker)
    worker.add_argument("--poll", type=float, default=0.5, help="seconds between looks at an empty queue")
    worker.add_argument("--parent-pid", type=int, help=argparse.SUPPRESS)
    worker.add_argument("--ready-fd", type=int, help=argparse.SUPPRESS)  # written to once the worker is ready
    worker.add_argument("--check", action="store_true", help="check the seed, the key and the database, then exit")
    add_backend_options(worker, "the workers run as Ray tasks of one CPU on the cluster")
    worker.add_argument("--workers", type=int, help="with --backend ray: worker tasks (default one per cluster CPU)")
    worker.set_defaults(run=_worker)
    user = actions.add_parser("create-user", help="add a user and print their API token (shown once)")
    _common(user)
    user.add_argument("name", help="the user's name: lower-case letters, digits, ., - and _")
    user.set_defaults(run=_create_user)


def add_submit_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("to a submission service (SPEC §11)")
    group.add_argument("--server", help="the service's URL: upload the agent (.py, or .zip with its weights)")
    group.add_argument(
        "--task",
        type=task_name,
        choices=[*TASKS, "all"],
        default="all",
        help=f"with --server: the task, by name or id: {known_tasks()}, or all (the default)",
    )
    group.add_argument("--name", help="the agent's name on the leaderboard (default: the file's name)")
    group.add_argument("--description", default="", help="with --server: a line about the agent on its entry")
    group.add_argument("--token-file", type=Path, help="file holding the API token (default: FOOTBALL_BENCH_TOKEN)")
    group.add_argument("--no-wait", action="store_true", help="print the job id and return")


def submit_to_server(args: argparse.Namespace) -> int:
    from football_bench.service.client import ServiceError, submit_command

    if len(args.results) != 1:
        raise ServiceError("with --server, submit one agent file: a .py, or a .zip holding one with its weights.")
    return submit_command(
        args.results[0],
        server=args.server,
        task=args.task,
        name=args.name,
        description=args.description,
        token_file=args.token_file,
        wait=not args.no_wait,
    )


def _require(*modules: str) -> None:
    """The service's dependencies are an extra: say how to get them rather than fail on an import."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise ValueError(f"this needs {', '.join(missing)}: pip install 'football-bench[service]'.")


SERVER_MODULES = ("fastapi", "uvicorn", "sqlalchemy", "alembic", "multipart")


def _logging() -> None:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s", stream=sys.stderr)
    logging.getLogger("alembic").setLevel(logging.WARNING)


def _url(args: argparse.Namespace) -> str:
    from football_bench.service.db import database_url

    if args.data.exists() and not args.data.is_dir():
        raise ValueError(f"--data {args.data} is a file; give the service's folder (made when missing).")
    args.data.mkdir(parents=True, exist_ok=True)
    return database_url(args.database, args.data)


def _check_counts(args: argparse.Namespace) -> None:
    for name, least in (
        ("workers", 0),
        ("lease", 0.1),
        ("max_attempts", 1),
        ("daily_limit", 1),
        ("max_upload_mb", 0.01),
    ):
        if getattr(args, name, None) is not None and getattr(args, name) < least:
            raise ValueError(f"--{name.replace('_', '-')} must be at least {least}.")


def _worker_args(args: argparse.Namespace) -> list[str]:
    """The server's worker options, passed on to the workers it starts."""
    out = ["--leaderboard", str(args.leaderboard), "--lease", str(args.lease), "--max-attempts", str(args.max_attempts)]
    out += ["--nice", str(args.nice)]
    out += ["--isolation", args.isolation, "--time-limit", str(args.time_limit)]
    out += ["--batch-timeout", str(args.batch_timeout), "--memory-limit", str(args.memory_limit)]
    for flag, value in (("--hidden-seed-file", args.hidden_seed_file), ("--signing-key", args.signing_key)):
        if value is not None:
            out += [flag, str(value)]
    return out + (["--allow-unsandboxed"] if args.allow_unsandboxed else [])


def _serve(args: argparse.Namespace) -> int:
    _require(*SERVER_MODULES)
    from football_bench.service.app import ServiceLimits
    from football_bench.service.server import serve

    _check_counts(args)
    _logging()
    limits = ServiceLimits(max_upload_bytes=int(args.max_upload_mb * 2**20), daily_submissions=args.daily_limit)
    return serve(
        host=args.host,
        port=args.port,
        data=args.data,
        database_url=_url(args),
        workers=args.workers,
        worker_args=_worker_args(args),
        limits=limits,
        registry=args.leaderboard,
        access_log=args.access_log,
    )


RAY_WORKER_RETRIES = 3
"""Restarts of a Ray worker task whose node or process was lost (its job returns to the queue with its lease)."""


def _worker_on_ray_task(command: list[str], log: str, env: dict[str, str]) -> int:
    """One worker, a Ray task: ``serve worker`` in a child process that dies with the task."""
    return run_child(command, log_path=log, env={**os.environ, **env}, cwd=os.getcwd())[0]


def _workers_on_ray(args: argparse.Namespace) -> int:
    """``serve worker --backend ray``: the workers as Ray tasks of one CPU each, until interrupted (which
    gives their jobs back to the queue)."""
    if args.workers is not None and args.workers < 1:
        raise ValueError("--workers must be at least 1.")
    data = args.data.resolve()
    args.data, args.leaderboard = data, args.leaderboard.resolve()
    for name in ("hidden_seed_file", "signing_key"):
        if getattr(args, name) is not None:
            setattr(args, name, Path(getattr(args, name)).resolve())
    command = [sys.executable, "-m", "football_bench.cli", "serve", "worker", "--data", str(data)]
    command += [*_worker_args(args), "--poll", str(args.poll)] + (["--check"] if args.check else [])
    env = {DATABASE_ENV: args.database} if args.database else {}
    data.mkdir(parents=True, exist_ok=True)
    with connected(args.address) as ray:
        n = worker_count(ray, args.workers)
        task = ray.remote(_worker_on_ray_task).options(num_cpus=1, max_retries=RAY_WORKER_RETRIES)
        refs = [task.remote(command, str(data / "ray-workers.log"), env) for _ in range(n)]
        print(f"serve worker: {n} workers on Ray; their log: {data / 'ray-workers.log'}", file=sys.stderr)
        signal.signal(signal.SIGTERM, signal.default_int_handler)
        try:
            return max(ray.get(refs))
        except KeyboardInterrupt:
            for ref in refs:
                ray.cancel(ref)  # each task stops its worker with SIGTERM: the job goes back to the queue
            ray.wait(refs, num_returns=n, timeout=30)
            return 0


def _worker(args: argparse.Namespace) -> int:
    _require("sqlalchemy", "alembic")
    check_backend(args.backend, args.address)
    if args.backend == "ray":
        return _workers_on_ray(args)
    from football_bench.evaluation.sandbox import resolve_isolation
    from football_bench.service.db import check_migrated, connect, sessions
    from football_bench.service.worker import Worker, WorkerConfig, load_verifier

    _check_counts(args)
    _logging()
    os.nice(max(0, args.nice))
    verifier = load_verifier(args.hidden_seed_file, args.signing_key, args.leaderboard)
    isolation = resolve_isolation(args.isolation)
    if isolation != "sandbox" and not args.allow_unsandboxed:
        raise ValueError(
            "the workers evaluate in the sandbox, and bubblewrap cannot run here (or --isolation process asked "
            "otherwise): install bubblewrap, or pass --allow-unsandboxed to accept the weaker isolation on purpose."
        )
    engine = connect(_url(args), pool_size=2)
    check_migrated(engine)
    config = WorkerConfig(
        data=args.data,
        isolation=isolation,
        limits=limits_from_args(args),
        lease_s=args.lease,
        poll_s=args.poll,
        max_attempts=args.max_attempts,
        parent_pid=args.parent_pid,
    )
    if args.ready_fd is not None:
        os.write(args.ready_fd, b"1")
        os.close(args.ready_fd)
    if not args.check:
        Worker(sessions(engine), verifier, config).run()
    return 0


def _create_user(args: argparse.Namespace) -> int:
    _require("sqlalchemy", "alembic")
    from football_bench.service.db import connect, migrate, sessions
    from football_bench.service.jobs import create_user

    engine = connect(_url(args))
    migrate(engine)
    token = create_user(sessions(engine), args.name)
    print(token)
    print(
        f"user {args.name} created; the token above is shown once: keep it (the service stores only its hash).",
        file=sys.stderr,
    )
    return 0
