"""Database setup: the SQLAlchemy engine, read and write sessions, and the Alembic upgrade.

SQLite runs in WAL mode, so readers never wait for a writer and a writer waits only for another
writer. A read session begins a deferred transaction (a snapshot, no lock); a write session begins
with `BEGIN IMMEDIATE`, taking the write lock before its first read, so that a transaction that read
cannot fail when it then writes. Other databases (PostgreSQL) use their own default transactions.

The writers of one process queue for SQLite's lock in Python (`_WriterGate`) before they ask SQLite for it:
SQLite's own wait is a poll whose sleeps grow to 100 ms, so the last of fifteen POSTs sent at once beside a
hundred readers took up to 2.2 s, asleep past the lock's release; queued here, 1.2 to 1.3 s
(bench/load-figures.md). Writers of other processes (the CLI, a backup) still meet at SQLite's lock, within the
busy timeout.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from alembic import command
from alembic.config import Config
from sqlalchemy import Connection, Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.orm import Session, sessionmaker

__all__ = [
    "BUSY_TIMEOUT_MS",
    "Sessions",
    "alembic_config",
    "make_engine",
    "make_sessions",
    "migration_connection",
    "sqlite_path",
    "upgrade_to_head",
]

BUSY_TIMEOUT_MS = 10_000
"""How long a SQLite write waits for another writer's lock before it fails as busy (ILCRC_BUSY_TIMEOUT_MS)."""
# Connections: every request thread (anyio's pool has 40) and the job writer may hold one at a time.
POOL = {"pool_size": 10, "max_overflow": 50, "pool_timeout": 10}
_WRITE = "ilcrc_write"
_HOLDS_GATE = "ilcrc_holds_gate"


def make_engine(url: str, *, busy_timeout_ms: int = BUSY_TIMEOUT_MS) -> Engine:
    """An engine for `url`; for SQLite: the file's folder created, WAL, the busy timeout, foreign keys, and
    `BEGIN IMMEDIATE` for connections that carry the write option (see `make_sessions`)."""
    parsed = make_url(url)
    if not parsed.drivername.startswith("sqlite"):
        return create_engine(url, pool_pre_ping=True, **POOL)
    if parsed.database and parsed.database != ":memory:":
        Path(parsed.database).parent.mkdir(parents=True, exist_ok=True)
    engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": busy_timeout_ms / 1000}, **POOL)
    event.listen(engine, "connect", functools.partial(_sqlite_on_connect, busy_timeout_ms=busy_timeout_ms))
    gate = _WriterGate(busy_timeout_ms / 1000)
    event.listen(engine, "begin", gate.begin)
    for ended in ("commit", "rollback"):
        event.listen(engine, ended, gate.end)
    event.listen(engine.pool, "checkin", gate.returned)  # a connection given back in a transaction
    return engine


def sqlite_path(url: str) -> Path | None:
    """The file of a SQLite database URL; None for another database or an in-memory one."""
    parsed = make_url(url)
    if not parsed.drivername.startswith("sqlite") or parsed.database in (None, "", ":memory:"):
        return None
    return Path(str(parsed.database))


def _sqlite_on_connect(dbapi_connection: Any, _record: Any, *, busy_timeout_ms: int) -> None:
    dbapi_connection.isolation_level = None  # SQLAlchemy emits BEGIN itself (below)
    cursor = dbapi_connection.cursor()
    for pragma in ("journal_mode=WAL", f"busy_timeout={busy_timeout_ms}", "foreign_keys=ON", "synchronous=NORMAL"):
        cursor.execute(f"PRAGMA {pragma}")
    cursor.close()


class _WriterGate:
    """The engine's write transactions one at a time, queued on a lock in this process (see the module
    docstring). A writer that waits longer than `timeout_s` for it goes on to SQLite's lock without it, where
    the busy timeout decides, as it did before the gate."""

    def __init__(self, timeout_s: float) -> None:
        self._lock = threading.Lock()
        self._timeout_s = timeout_s

    def begin(self, connection: Connection) -> None:
        if not connection.get_execution_options().get(_WRITE, False):
            connection.exec_driver_sql("BEGIN")
            return
        connection.info[_HOLDS_GATE] = self._lock.acquire(timeout=self._timeout_s)
        try:
            connection.exec_driver_sql("BEGIN IMMEDIATE")
        except BaseException:
            self.end(connection)
            raise

    def end(self, connection: Connection) -> None:
        self._release(connection.info)

    def returned(self, _dbapi_connection: Any, record: Any) -> None:
        self._release(record.info)

    def _release(self, info: dict[Any, Any]) -> None:
        if info.pop(_HOLDS_GATE, False):
            self._lock.release()


@dataclass(frozen=True)
class Sessions:
    """The two session factories: `read()` for requests that only read, `write()` for the rest, and their
    engine."""

    read: sessionmaker[Session]
    write: sessionmaker[Session]
    engine: Engine

    def checkpoint(self) -> None:
        """SQLite: copy the write-ahead log into the database file now, without waiting for any reader or
        writer (PASSIVE). SQLite checkpoints by itself in the commit that takes the log past 1000 pages, and a
        default run's result is about 700: the job writer calls this once a run's `done` is out and the results
        since the last call hold `runner.CHECKPOINT_BYTES`, so that the next run's commit does not pay for the
        last one's checkpoint (30-60 ms here). Other databases: nothing."""
        if self.engine.dialect.name == "sqlite":
            raw = self.engine.raw_connection()  # the driver's own: no BEGIN, which a checkpoint cannot be in
            try:
                raw.driver_connection.execute("PRAGMA wal_checkpoint(PASSIVE)")  # type: ignore[union-attr]
            finally:
                raw.close()


def make_sessions(engine: Engine) -> Sessions:
    """Read and write sessions on one connection pool; loaded objects stay usable after commit."""
    writer = engine.execution_options(**{_WRITE: True})
    return Sessions(
        read=sessionmaker(engine, expire_on_commit=False),
        write=sessionmaker(writer, expire_on_commit=False),
        engine=engine,
    )


def alembic_config(migrations_dir: Path) -> Config:
    """An Alembic config pointing at `migrations_dir` (the package's migrations)."""
    cfg = Config()
    cfg.set_main_option("script_location", str(migrations_dir))
    return cfg


def upgrade_to_head(engine: Engine, migrations_dir: Path) -> None:
    """Upgrade the database behind `engine` to the newest migration (see `migration_connection`)."""
    cfg = alembic_config(migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, "head")


@contextmanager
def migration_connection(connection: Connection) -> Iterator[None]:
    """A write transaction on `connection` for migrations, committed at the end. A migration may commit in
    between (0012 commits each run it rewrites), and the next statement begins the next write transaction.
    On SQLite, foreign keys are off meanwhile (a table that batch mode rebuilds is dropped and recreated,
    which would otherwise cascade to its children) and checked before the commit."""
    sqlite = connection.dialect.name == "sqlite"
    if sqlite:  # a pragma that only works outside a transaction: on the driver's connection, before BEGIN
        connection.connection.driver_connection.execute("PRAGMA foreign_keys=OFF")  # type: ignore[union-attr]
    writer = connection.execution_options(**{_WRITE: True})
    writer.begin()
    try:
        yield
        if sqlite:
            broken = writer.exec_driver_sql("PRAGMA foreign_key_check").fetchall()
            if broken:
                raise RuntimeError(f"the migration left {len(broken)} rows with broken foreign keys")
        writer.commit()
    except BaseException:
        writer.rollback()
        raise
    finally:
        if sqlite:
            connection.connection.driver_connection.execute("PRAGMA foreign_keys=ON")  # type: ignore[union-attr]
