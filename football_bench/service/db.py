"""Database connections: SQLite in the data folder by default, PostgreSQL for a cluster;
the schema is brought to the latest migration with Alembic."""

from __future__ import annotations

import sys
from pathlib import Path

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

MIGRATIONS = Path(__file__).with_name("migrations")
SQLITE_FILE = "service.db"
SQLITE_BUSY_TIMEOUT_S = 30.0
"""How long a writer waits for SQLite's lock: workers, the server and their writes share one file."""


def database_url(database: str | None, data: Path) -> str:
    """The SQLAlchemy URL: ``database`` as given (``postgresql://`` means psycopg 3), or the
    SQLite file in the data folder."""
    if database is None:
        return f"sqlite:///{(data / SQLITE_FILE).resolve()}"
    url = make_url(database)
    if url.drivername == "postgresql":
        url = url.set(drivername="postgresql+psycopg")
    if url.get_backend_name() not in ("sqlite", "postgresql"):
        raise ValueError(f"--database {url.get_backend_name()}://...: the service runs on SQLite or PostgreSQL.")
    return url.render_as_string(hide_password=False)


def connect(url: str, pool_size: int = 5) -> Engine:
    """An engine for ``url``; SQLite gets write-ahead logging (readers never wait for the
    writer) and a busy timeout, both set on every connection."""
    if make_url(url).get_backend_name() == "sqlite":
        engine = create_engine(url, connect_args={"timeout": SQLITE_BUSY_TIMEOUT_S}, pool_size=pool_size)

        @event.listens_for(engine, "connect")
        def _pragmas(dbapi_connection, _record) -> None:
            cursor = dbapi_connection.cursor()
            cursor.execute("PRAGMA journal_mode=WAL")
            cursor.execute("PRAGMA synchronous=NORMAL")
            cursor.execute("PRAGMA foreign_keys=ON")
            cursor.close()

        return engine
    return create_engine(url, pool_size=pool_size, max_overflow=2 * pool_size, pool_pre_ping=True)


def sessions(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(engine, expire_on_commit=False)


def alembic_config(engine: Engine):
    from alembic.config import Config

    config = Config(stdout=sys.stdout)  # alembic's default is the sys.stdout of its import, maybe closed since
    config.set_main_option("script_location", str(MIGRATIONS))
    config.attributes["engine"] = engine
    return config


def migrate(engine: Engine) -> None:
    """Create or upgrade the schema to the latest migration (safe to run again)."""
    from alembic import command

    command.upgrade(alembic_config(engine), "head")


def check_migrated(engine: Engine) -> None:
    """Raise ``ValueError`` unless the schema is at the latest migration (a worker never
    migrates: the server does, once)."""
    from alembic.runtime.migration import MigrationContext
    from alembic.script import ScriptDirectory

    head = ScriptDirectory.from_config(alembic_config(engine)).get_current_head()
    with engine.connect() as connection:
        current = MigrationContext.configure(connection).get_current_revision()
    if current != head:
        raise ValueError(
            f"the database is at migration {current}, not {head}: start `football-bench serve` on it once "
            "(it migrates), then the workers."
        )
