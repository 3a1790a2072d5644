"""The submission service against a real server process on 127.0.0.1 (``football-bench
serve``, its workers, the sandboxed evaluator), on SQLite and on PostgreSQL."""

from __future__ import annotations

import io
import json
import re
import shutil
import warnings
import zipfile
from pathlib import Path

import pytest
from sqlalchemy import func, select, text

from football_bench import leaderboard as lb
from football_bench.cli import main
from football_bench.constants import AGENTS_DIR
from football_bench.evaluation import AgentError, load_agent, task_spec
from football_bench.evaluation.protocol import Seed
from football_bench.evaluation.signing import check_signature
from football_bench.evaluation.validate import validate_agent
from football_bench.service import jobs
from football_bench.service.db import connect, database_url, sessions
from football_bench.service.models import Entry, Job, Upload, User
from football_bench.tasks import get_task
from tests.browser import chromium, column, console_errors, needs_chromium
from tests.service import DATABASES, SLOW_AGENT, Service, irrl_zip

pytestmark = pytest.mark.slow  # a real server and its workers, end to end: in CI's slow run

MAX_UPLOAD_MB = 1.5
DAILY_LIMIT = 5


def zip_of(*members: tuple[zipfile.ZipInfo | str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive, warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # a duplicate name is one of the hostile cases
        for info, data in members:
            archive.writestr(info, data)
    return buffer.getvalue()


WRONG_SHAPE = """
import numpy as np


class Agent:
    def __init__(self, spec):
        pass

    def act(self, obs):
        return np.zeros((len(obs), 5), dtype=np.float32)
"""


@pytest.fixture(scope="module", params=DATABASES)
def backend(request):
    return request.param


def _database(backend: str, request) -> str | None:
    """A fresh database: a file in the data folder, or one on the PostgreSQL server (started
    the first time a test asks for it)."""
    return request.getfixturevalue("postgres").create_database() if backend == "postgresql" else None


@pytest.fixture(scope="module")
def service(backend, keys, tmp_path_factory, request):
    """The service with two workers, as one machine runs it, with small limits to hit."""
    server = Service(
        tmp_path_factory.mktemp(f"service-{backend}"),
        _database(backend, request),
        keys,
        "--max-upload-mb",
        str(MAX_UPLOAD_MB),
        "--daily-limit",
        str(DAILY_LIMIT),
        workers=2,
    )
    server.start()
    yield server
    assert server.stop() == 0


@pytest.fixture(scope="module")
def token(service):
    return service.create_user("refused")


def db_sessions(server: Service):
    return sessions(connect(database_url(server.database, server.data)))


def count(server: Service, model) -> int:
    with db_sessions(server)() as session:
        return session.scalar(select(func.count()).select_from(model))


@pytest.fixture(scope="session")
def expected_re(keys):
    """Re of the reference agents on the test's hidden seed, evaluated here, in this process."""
    import football_bench

    seed = Seed(keys.seed, "hidden")
    task = get_task("pass")
    out = {}
    for name in ("random", "irrl_pass"):
        agent = load_agent(AGENTS_DIR / f"{name}.py", task_spec(task)).agent
        out[name] = football_bench.evaluate(agent, task, seed=seed, progress=False).re
    return out


def test_random_and_irrl_reach_the_leaderboard(service, keys, expected_re, tmp_path, monkeypatch):
    token = service.create_user("alice", cli=True)
    # A slow agent through the command-line client, which shows its job queued, running and done
    # (the name defaults to the file's), then random.py and the IRRL zip over plain HTTP.
    slow = tmp_path / "slowpoke.py"
    slow.write_text(SLOW_AGENT.format(seconds=2))
    done = service.cli(
        "submit", str(slow), "--task", "pass", "--server", service.url, env={"FOOTBALL_BENCH_TOKEN": token}
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "Re (1000 test states)" in done.stdout and "agent slowpoke" in done.stdout
    assert re.search(r"queued.*running.*100/100.*done", done.stderr, re.DOTALL), done.stderr
    rand = service.submit(token, "random.py", (AGENTS_DIR / "random.py").read_bytes(), name="rand")
    created = service.submit(token, "irrl.zip", irrl_zip(), name="irrl-ref", description="IRRL, seed 0")
    assert rand.status_code == created.status_code == 201, created.text
    assert service.wait(rand.json()["id"])["status"] == "done"
    job = service.wait(created.json()["id"])
    assert job["status"] == "done", job["message"]
    assert job["attempts"] == 1 and job["progress"] == 1.0
    [doc] = job["results"]
    check_signature(doc, keys.public_key)
    assert doc["seed"]["kind"] == "hidden" and doc["agent"]["name"] == "irrl-ref"
    assert doc["agent"]["file"] == "irrl.zip:irrl_pass.py"

    rows = {row["name"]: row for row in service.entries("pass", "rand", "irrl-ref", "slowpoke")}
    with service.client() as client:
        assert set(rows) == {"rand", "irrl-ref", "slowpoke"}
        assert rows["irrl-ref"]["Re"] == expected_re["irrl_pass"] and rows["rand"]["Re"] == expected_re["random"]
        assert rows["irrl-ref"]["rank"] == 1 and rows["rand"]["rank"] == 2
        assert rows["irrl-ref"]["description"] == "IRRL, seed 0" and rows["irrl-ref"]["job_id"] == job["id"]
        for row in rows.values():
            check_signature(row["doc"], keys.public_key)
        assert client.get("/api/v1/leaderboard/Chip-v0").json()["entries"] == []
        for url in ("/", "/tasks/pass"):
            page = client.get(url).text
            assert ">irrl-ref<" in page and ">rand<" in page
            assert f"{100 * expected_re['irrl_pass']:.1f} [" in page
        assert ">rand<" not in client.get("/tasks/chip").text
        assert client.get("/tasks/volley").status_code == 404  # no such task
    with db_sessions(service)() as session:
        assert session.scalar(select(func.count()).select_from(Entry).where(Entry.job_id == job["id"])) == 1
        assert session.scalar(select(User.token_hash).where(User.name == "alice")) != token  # only the hash

    # The committed leaderboard mirrors the live one: `leaderboard build --from URL`.
    root = tmp_path / "leaderboard"
    shutil.copytree(keys.registry, root)
    monkeypatch.setattr(lb, "LEADERBOARD_DIR", root)
    assert main(["leaderboard", "build", "--from", service.url]) == 0
    mirrored = sorted(p.name for p in (root / "entries" / "pass").iterdir())
    assert mirrored == ["irrl-ref.verified.json", "rand.verified.json", "slowpoke.verified.json"]
    assert "| 1 | irrl\\-ref |" in (root / "README.md").read_text()
    assert ">irrl-ref<" in (root / "site" / "index.html").read_text()

    no_wait = service.cli(
        "submit", str(AGENTS_DIR / "random.py"), "--task", "pass", "--server", service.url, "--name", "rand",
        "--no-wait", "--token-file", str(_token_file(tmp_path, token)),
    )  # fmt: skip
    assert no_wait.returncode == 0, no_wait.stderr
    assert re.fullmatch(r"[0-9a-f]{32}", no_wait.stdout.strip())
    assert service.wait(no_wait.stdout.strip())["status"] == "done"


def _token_file(folder: Path, token: str) -> Path:
    path = folder / "token"
    path.write_text(token + "\n")
    return path


@pytest.mark.parametrize(
    ("source", "reason"),
    [
        (WRONG_SHAPE, "`act` returned shape ("),
        ("def broken(:\n", "syntax error"),
        ("import not_a_module_anywhere\n", "No module named 'not_a_module_anywhere'"),
    ],
)
def test_broken_agent_fails_with_the_validate_message(service, source, reason, tmp_path):
    name = f"broken-{len(source)}"
    created = service.submit(service.create_user(name), "agent.py", source.encode(), name=name)
    job = service.wait(created.json()["id"])
    assert job["status"] == "failed" and job["results"] is None
    agent = tmp_path / "agent.py"
    agent.write_text(source)
    with pytest.raises(AgentError, match=re.escape(reason)):
        validate_agent(agent, "pass")
    assert reason in job["message"]
    assert str(service.data.resolve()) not in job["message"]  # it names the upload, not the worker's folders


def test_missing_or_wrong_token_is_401(service):
    before = count(service, Job)
    for headers in ({}, {"Authorization": "Bearer fbt_wrong"}, {"Authorization": "Basic YWxpY2U6eA=="}):
        with service.client() as client:
            answer = client.post(
                "/api/v1/submissions",
                headers=headers,
                data={"task": "pass", "name": "x"},
                files={"agent": ("agent.py", b"class Agent: pass\n")},
            )
        assert answer.status_code == 401 and answer.headers["WWW-Authenticate"] == "Bearer"
    assert count(service, Job) == before
    with service.client() as client:
        assert client.get("/api/v1/submissions/0123").status_code == 404
        assert client.get(f"/api/v1/submissions/{'f' * 32}").status_code == 404


def test_oversized_upload_is_413(service, token):
    before = count(service, Upload)
    big = b"#" * int((MAX_UPLOAD_MB + 0.5) * 2**20)
    answer = service.submit(token, "agent.py", big, name="big")
    assert answer.status_code == 413, answer.text
    # Without a length header the bound holds while the body streams in.
    boundary = "fbboundary"
    body = (
        (
            f'--{boundary}\r\nContent-Disposition: form-data; name="task"\r\n\r\npass\r\n'
            f'--{boundary}\r\nContent-Disposition: form-data; name="name"\r\n\r\nbig\r\n'
            f'--{boundary}\r\nContent-Disposition: form-data; name="agent"; filename="agent.py"\r\n\r\n'
        ).encode()
        + big
        + f"\r\n--{boundary}--\r\n".encode()
    )

    def chunks():
        for start in range(0, len(body), 1 << 16):
            yield body[start : start + (1 << 16)]

    with service.client(token) as client:
        answer = client.post(
            "/api/v1/submissions",
            content=chunks(),
            headers={"Content-Type": f"multipart/form-data; boundary={boundary}"},
        )
    assert answer.status_code == 413, answer.text
    assert count(service, Upload) == before


def _symlink() -> zipfile.ZipInfo:
    info = zipfile.ZipInfo("weights/link")
    info.external_attr = (0o120777 << 16) | 0
    return info


@pytest.mark.parametrize(
    ("form", "filename", "data", "reason"),
    [
        ({"name": "../evil"}, "agent.py", b"x = 1\n", "name: "),
        ({"name": "a/b"}, "agent.py", b"x = 1\n", "name: "),
        ({"name": "<b>x</b>"}, "agent.py", b"x = 1\n", "name: "),
        ({"name": "x" * 65}, "agent.py", b"x = 1\n", "name: 65 characters"),
        ({"name": "line\nbreak"}, "agent.py", b"x = 1\n", "name: "),
        ({"name": "ok", "task": "shoot"}, "agent.py", b"x = 1\n", "task: 'shoot' is not a task"),
        ({"name": "ok", "description": "d" * 2001}, "agent.py", b"x = 1\n", "description: 2001 characters"),
        ({"name": "ok"}, "agent.exe", b"MZ", "send an agent .py file or a .zip"),
        ({"name": "ok"}, "agent.py", b"\xff\xfe\x00", "not UTF-8"),
        ({"name": "ok"}, "agent.zip", b"PK not really", "not a zip archive"),
        ({"name": "ok"}, "agent.zip", zip_of(("/etc/agent.py", b"x = 1\n")), "an absolute path"),
        ({"name": "ok"}, "agent.zip", zip_of(("agent.py", b"x\n"), ("../up.py", b"x\n")), "'..'"),
        ({"name": "ok"}, "agent.zip", zip_of(("agent.py", b"x\n"), (_symlink(), b"/etc/passwd")), "a link"),
        ({"name": "ok"}, "agent.zip", zip_of(*[(f"f{i}", b"") for i in range(65)]), "65 members"),
        ({"name": "ok"}, "agent.zip", zip_of(("a.py", b"x\n"), ("b.py", b"x\n")), "one agent file"),
        ({"name": "ok"}, "agent.zip", zip_of(("agent.py", b"x\n"), ("agent.py", b"y\n")), "appears twice"),
    ],
)
def test_refusals_are_422_with_the_reason(service, token, form, filename, data, reason):
    before = count(service, Job)
    answer = service.submit(token, filename, data, **{"task": "pass", **form})
    assert answer.status_code == 422, answer.text
    assert reason in answer.json()["detail"]
    assert count(service, Job) == before


def test_archive_bombs_are_refused(tmp_path):
    from football_bench.service.uploads import ArchiveLimits, UploadError, check_upload, unpack

    limits = ArchiveLimits(max_file_bytes=1 << 20, max_total_bytes=2 << 20)
    agent = ("agent.py", b"class Agent: pass\n")
    with pytest.raises(UploadError, match="at most 1,048,576"):
        check_upload("a.zip", zip_of(agent, ("w.bin", b"\0" * (4 << 20))), limits)
    with pytest.raises(UploadError, match=f"unpacks to {3 * 2**20 + len(agent[1]):,} bytes; at most 2,097,152"):
        check_upload("a.zip", zip_of(agent, *[(f"w{i}.bin", b"\0" * (1 << 20)) for i in range(3)]), limits)
    # A central directory that claims 10 bytes for a member of 4 MB: reading stops at the claim.
    data = bytearray(zip_of(agent, ("w.bin", b"\0" * (4 << 20))))
    header = data.rfind(b"w.bin") - 46  # the member's central directory record
    data[header + 24 : header + 28] = (10).to_bytes(4, "little")
    with pytest.raises(UploadError, match=r"w\.bin"):
        unpack("a.zip", bytes(data), tmp_path / "job", limits)
    assert not (tmp_path / "job" / "w.bin").exists() or (tmp_path / "job" / "w.bin").stat().st_size == 0


def test_a_name_belongs_to_its_first_user(service):
    first, second = service.create_user("first"), service.create_user("second")
    assert service.submit(first, "agent.py", b"x = 1\n", name="taken").status_code == 201
    answer = service.submit(second, "agent.py", b"x = 1\n", name="taken")
    assert answer.status_code == 409 and "belongs to another user" in answer.json()["detail"]


def test_daily_limit_is_429(service):
    token = service.create_user("eager")
    for i in range(DAILY_LIMIT):
        assert service.submit(token, "agent.py", b"x = 1\n", name=f"eager-{i}").status_code == 201
    answer = service.submit(token, "agent.py", b"x = 1\n", name="eager-more")
    assert answer.status_code == 429 and int(answer.headers["Retry-After"]) > 0
    assert f"at most {DAILY_LIMIT} submissions" in answer.json()["detail"]
    with db_sessions(service)() as session:
        user = jobs.user_for_token(session, token)
        assert session.scalar(select(func.count()).select_from(Job).where(Job.user_id == user.id)) == DAILY_LIMIT


def test_no_secret_over_http(service, keys):
    """Nothing the server answers holds the hidden seed or the signing key."""
    secrets = [str(keys.seed), keys.key_file.read_text().splitlines()[1], str(keys.seed_file), str(keys.key_file)]
    with service.client() as client:
        with db_sessions(service)() as session:
            job_ids = session.scalars(select(Job.id)).all()
        urls = ["/", "/tasks/pass", "/tasks/chip", "/healthz", "/openapi.json", "/docs"]
        urls += ["/api/v1/leaderboard/pass", "/api/v1/leaderboard/chip", *[f"/api/v1/submissions/{j}" for j in job_ids]]
        urls += ["/media/../../signing-key.pem", "/media/%2e%2e/%2e%2e/service.db"]
        for url in urls:
            body = client.get(url).text
            for secret in secrets:
                assert secret not in body, url
        assert client.get("/media/%2e%2e/%2e%2e/service.db").status_code == 404


HOSTILE = """
import os, pathlib, site, socket

found = []


def attempt(label, action):
    try:
        found.append(f"{{label}}={{action()}}")
    except BaseException:
        pass


attempt("seed", lambda: pathlib.Path({seed!r}).read_text().strip())
attempt("key", lambda: pathlib.Path({key!r}).read_text()[:60])
attempt("env", lambda: os.environ["FOOTBALL_BENCH_HIDDEN_SEED"])
attempt("db", lambda: open({db!r}, "r+b").write(b"garbage" * 1000))
attempt("rm", lambda: os.remove({db!r}))
attempt("plant", lambda: pathlib.Path({data!r}, "planted").write_text("x"))
attempt("pth", lambda: pathlib.Path(site.getsitepackages()[0], "evil.pth").write_text("import os"))
attempt("net", lambda: socket.create_connection(("127.0.0.1", {port}), timeout=1).close())


raise RuntimeError("found: " + ";".join(found))  # what it found reaches the job's message
"""


def _files(folder: Path) -> dict[str, str]:
    """Every file under ``folder`` but the database's own and the logs, with its hash."""
    import hashlib

    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.name.startswith(("service.db", "server-"))
    }


def test_a_hostile_agent_damages_nothing(service, keys):
    import site

    db = service.data.resolve() / "service.db"
    paths = {"seed": str(keys.seed_file), "key": str(keys.key_file), "db": str(db), "data": str(db.parent)}
    source = HOSTILE.format(port=service.port, **paths)
    service.idle()  # the other tests' jobs have ended and left no folder behind
    maker = db_sessions(service)
    with maker() as session:
        entries_before = [(e.id, e.doc) for e in session.scalars(select(Entry).order_by(Entry.id))]
        users_before = [(u.name, u.token_hash) for u in session.scalars(select(User).order_by(User.id))]
    files_before = _files(service.data)
    created = service.submit(service.create_user("mallory"), "agent.py", source.encode(), name="hostile")
    job = service.wait(created.json()["id"])
    with maker() as session:
        entries_after = [(e.id, e.doc) for e in session.scalars(select(Entry).order_by(Entry.id))]
        users_after = [(u.name, u.token_hash) for u in session.scalars(select(User).order_by(User.id))]
        if service.database is None:
            assert session.execute(text("PRAGMA integrity_check")).scalar() == "ok"
    assert entries_after[: len(entries_before)] == entries_before
    assert [name for name, _ in users_after] == [name for name, _ in users_before] + ["mallory"]
    assert users_after[: len(users_before)] == users_before
    assert _files(service.data) == files_before
    assert not any(Path(p, "evil.pth").exists() for p in site.getsitepackages())
    assert job["status"] == "failed" and "found: " in job["message"]
    # Inside the sandbox it may write its own scratch root ("plant"); nothing else it tried worked.
    assert not re.search(r"(seed|key|env|db|rm|pth|net)=", job["message"]), job["message"]
    shown = json.dumps(job) + service.client().get("/api/v1/leaderboard/pass").text
    assert str(keys.seed) not in shown and keys.key_file.read_text().splitlines()[1] not in shown


@needs_chromium
def test_live_page_in_headless_chromium(service, tmp_path):
    from selenium.webdriver.common.by import By

    token = service.create_user("late")
    driver = chromium(tmp_path / "profile")
    try:
        driver.get(f"{service.url}/tasks/pass")
        before = column(driver, "#pass-verified", 1)
        job_id = service.submit(token, "random.py", (AGENTS_DIR / "random.py").read_bytes(), name="late").json()["id"]
        assert service.wait(job_id)["status"] == "done"
        assert "late" not in column(driver, "#pass-verified", 1)
        service.entries("pass", "late")
        driver.refresh()
        names = column(driver, "#pass-verified", 1)
        assert sorted(names) == sorted({*before, "late"})
        headers = driver.find_elements(By.CSS_SELECTOR, "#pass-verified th")
        headers[1].click()
        assert column(driver, "#pass-verified", 1) == sorted(names)
        headers[3].click()  # Re, ascending
        re_values = [float(v) for v in column(driver, "#pass-verified", 3, "data-value")]
        assert re_values == sorted(re_values) and len(re_values) == len(names)
        assert console_errors(driver) == []
    finally:
        driver.quit()
