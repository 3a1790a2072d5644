"""The HTTP API (FastAPI): submissions, their jobs, the leaderboard as JSON and as the live page.

Reads are public; every write needs ``Authorization: Bearer TOKEN``. The server process
never loads the hidden seed or the signing key: only workers do.
"""

import contextlib
import datetime as dt
import re
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Annotated, Any

from fastapi import Depends, FastAPI, File, Form, HTTPException, UploadFile
from fastapi.responses import HTMLResponse, JSONResponse, Response
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict
from sqlalchemy import func, select, text

from football_bench.service import jobs
from football_bench.service.board import MEDIA, Board
from football_bench.service.db import connect, sessions
from football_bench.service.models import DONE, FAILED, NAME_MAX, QUEUED, RUNNING, Job, User
from football_bench.service.uploads import ArchiveLimits, UploadError, check_upload
from football_bench.tasks import TASKS, get_task

API = "/api/v1"
FORM_OVERHEAD_BYTES = 64 << 10
"""Room in a request for the form's other fields and boundaries, beside the upload itself."""
_JOB_ID = re.compile(r"[0-9a-f]{32}")
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")


@dataclass(frozen=True)
class ServiceLimits:
    max_upload_bytes: int = 16 << 20
    daily_submissions: int = 20
    description_max: int = 2000
    archive: ArchiveLimits = field(default_factory=ArchiveLimits)


class Created(BaseModel):
    id: str
    status: str
    url: str


class JobOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: str
    status: str
    """queued, running, done or failed."""
    progress: float
    """The evaluator's progress over all the job's tasks, 0 to 1."""
    name: str
    description: str
    tasks: list[str]
    filename: str
    attempts: int
    message: str | None
    """Why the job failed: the evaluator's message."""
    created_at: dt.datetime
    started_at: dt.datetime | None
    finished_at: dt.datetime | None
    results: list[dict[str, Any]] | None
    """When done: the signed result documents, one per task."""


class Health(BaseModel):
    status: str
    queued: int
    running: int
    max_upload_bytes: int
    daily_submissions: int


class BodyLimit:
    """Refuse request bodies past ``max_bytes`` with 413, by their length header or, without
    one, while they stream: nothing past the bound is read."""

    def __init__(self, app, max_bytes: int) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope["headers"]).get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > self.max_bytes):
            response = JSONResponse({"detail": self._detail()}, status_code=413, headers={"Connection": "close"})
            return await response(scope, receive, send)
        seen = 0

        async def limited() -> dict:
            nonlocal seen
            message = await receive()
            seen += len(message.get("body", b""))
            if seen > self.max_bytes:
                raise HTTPException(413, self._detail())
            return message

        return await self.app(scope, limited, send)

    def _detail(self) -> str:
        return f"the request is larger than {self.max_bytes:,} bytes; uploads are bounded (see /healthz's limits)."


def _bad(reason: str) -> HTTPException:
    return HTTPException(422, reason)


def _check_text(label: str, value: str, max_len: int, multiline: bool = False) -> str:
    if len(value) > max_len:
        raise _bad(f"{label}: {len(value)} characters; at most {max_len}.")
    if _CONTROL.search(value) or (not multiline and "\n" in value):
        raise _bad(f"{label}: control characters are not allowed.")
    return value


def _tasks(task: str) -> list[str]:
    if task == "all":
        return list(TASKS)
    if task not in TASKS:
        raise _bad(f"task: {task!r} is not a task; use one of {', '.join(TASKS)} or all.")
    return [task]


class _Ended:
    """The answers for jobs that ended (done or failed: they never change again), so that
    clients polling finished jobs cost no query; past ``size`` the oldest is dropped."""

    def __init__(self, size: int = 4096) -> None:
        self._bodies: OrderedDict[str, bytes] = OrderedDict()
        self._size = size
        self._lock = threading.Lock()

    def get(self, job_id: str) -> bytes | None:
        with self._lock:
            return self._bodies.get(job_id)

    def put(self, job_id: str, body: bytes) -> None:
        with self._lock:
            self._bodies[job_id] = body
            if len(self._bodies) > self._size:
                self._bodies.popitem(last=False)


def create_app(
    database_url: str, registry: Path, limits: ServiceLimits = ServiceLimits(), pool_size: int = 8
) -> FastAPI:
    """The service's ASGI app on the database at ``database_url`` (already migrated); its
    leaderboard shows the entries that check against ``registry`` (a leaderboard folder's
    registered seed fingerprint and public key)."""
    engine = connect(database_url, pool_size=pool_size)
    maker = sessions(engine)
    board = Board(maker, registry)
    ended = _Ended()

    @contextlib.asynccontextmanager
    async def lifespan(_app: FastAPI):
        board.start()
        yield
        board.stop()
        engine.dispose()

    app = FastAPI(
        lifespan=lifespan,
        title="football-bench submission service",
        version="1",
        summary="Upload an agent, follow its job, read the verified leaderboard (SPEC §11).",
        docs_url="/docs",
    )
    app.add_middleware(BodyLimit, max_bytes=limits.max_upload_bytes + FORM_OVERHEAD_BYTES)
    bearer = HTTPBearer(auto_error=False, description="The API token printed by `football-bench serve create-user`.")

    def current_user(credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> User:
        if credentials is not None and credentials.scheme.lower() == "bearer":
            with maker() as session:
                user = jobs.user_for_token(session, credentials.credentials)
            if user is not None:
                return user
        raise HTTPException(
            401, "a valid API token is needed: Authorization: Bearer TOKEN", {"WWW-Authenticate": "Bearer"}
        )

    @app.get("/healthz", response_model=Health, tags=["service"])
    def healthz() -> Health:
        with maker() as session:
            session.execute(text("SELECT 1"))
            counts = dict(
                session.execute(
                    select(Job.status, func.count()).where(Job.status.in_([QUEUED, RUNNING])).group_by(Job.status)
                ).all()
            )
        return Health(
            status="ok",
            queued=counts.get(QUEUED, 0),
            running=counts.get(RUNNING, 0),
            max_upload_bytes=limits.max_upload_bytes,
            daily_submissions=limits.daily_submissions,
        )

    @app.post(f"{API}/submissions", status_code=201, response_model=Created, tags=["submissions"])
    def submit(
        user: Annotated[User, Depends(current_user)],
        task: Annotated[str, Form(description=f"{', '.join(TASKS)} or all")],
        agent: Annotated[UploadFile, File(description="an agent .py file, or a .zip holding one with its weights")],
        name: Annotated[str, Form(description=f"the agent's name on the leaderboard (≤ {NAME_MAX} characters)")],
        description: Annotated[str, Form()] = "",
    ) -> JSONResponse:
        """Queue an agent for evaluation on the hidden seed; poll the returned job."""
        tasks = _tasks(task)
        try:
            jobs.check_name(name, "name")
        except ValueError as exc:
            raise _bad(str(exc)) from None
        description = _check_text("description", description.strip(), limits.description_max, multiline=True)
        filename = _check_text("agent", PurePosixPath(agent.filename or "").name, 255)
        data = agent.file.read(limits.max_upload_bytes + 1)
        if len(data) > limits.max_upload_bytes:
            raise HTTPException(413, f"the upload is larger than {limits.max_upload_bytes:,} bytes.")
        try:
            check_upload(filename, data, limits.archive)
        except UploadError as exc:
            raise _bad(f"agent: {exc}") from None
        try:
            job_id = jobs.submit(
                maker,
                user.id,
                name=name,
                description=description,
                tasks=tasks,
                filename=filename,
                data=data,
                daily_limit=limits.daily_submissions,
            )
        except jobs.QuotaError as exc:
            raise HTTPException(429, str(exc), {"Retry-After": str(exc.retry_after_s)}) from None
        except jobs.NameTaken as exc:
            raise HTTPException(409, str(exc)) from None
        url = f"{API}/submissions/{job_id}"
        return JSONResponse(
            Created(id=job_id, status=QUEUED, url=url).model_dump(), status_code=201, headers={"Location": url}
        )

    @app.get(f"{API}/submissions/{{job_id}}", response_model=JobOut, tags=["submissions"])
    def submission(job_id: str) -> Response:
        """A job: its status and progress; when done, the signed results; when failed, why."""
        if (cached := ended.get(job_id)) is not None:
            return Response(cached, media_type="application/json")
        job = None
        if _JOB_ID.fullmatch(job_id):
            with maker() as session:
                job = session.get(Job, job_id)
        if job is None:
            raise HTTPException(404, "no such submission.")
        body = JobOut.model_validate(job).model_dump_json().encode()
        if job.status in (DONE, FAILED):
            ended.put(job_id, body)
        return Response(body, media_type="application/json")

    def _task(task: str) -> str:
        try:
            return get_task(task).name
        except ValueError as exc:
            raise HTTPException(404, str(exc)) from None

    @app.get(f"{API}/leaderboard/{{task}}", tags=["leaderboard"])
    async def leaderboard(task: str) -> Response:
        """The task's verified entries, ranked (ties share a rank), each with its signed document."""
        return Response(board.current().json[_task(task)], media_type="application/json")

    @app.get("/", response_class=HTMLResponse, tags=["leaderboard"])
    async def page() -> HTMLResponse:
        return HTMLResponse(board.current().pages[None])

    @app.get("/tasks/{task}", response_class=HTMLResponse, tags=["leaderboard"])
    async def task_page(task: str) -> HTMLResponse:
        return HTMLResponse(board.current().pages[_task(task)])

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> Response:
        return Response(status_code=204)

    if MEDIA.is_dir():
        app.mount("/media", StaticFiles(directory=MEDIA), name="media")
    return app
