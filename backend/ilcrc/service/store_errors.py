"""What a database error means: the store is busy, away, or out of disk, or it refused the statement.

The first three pass: a write that meets them is worth repeating (`runner.JobManager` does, with backoff),
and a request that meets them is told to come back (`failures`: 503 with `Retry-After`, or 507 for a full
disk). A refusal (a constraint, a type the column cannot hold, a bug in a statement) does not pass by
itself.

- `busy`: SQLite's SQLITE_BUSY or SQLITE_LOCKED; PostgreSQL's 55P03 (lock not available), 40001, 40P01 or
  53300 (too many connections); every pooled connection of the service in use.
- `full`: SQLITE_FULL; PostgreSQL's 53100 (disk full).
- `away`: SQLITE_IOERR, SQLITE_CANTOPEN, SQLITE_READONLY or SQLITE_PROTOCOL; a PostgreSQL SQLSTATE of class 08
  (connection), 53 (resources), 57 (shut down) or 58 (system); a connection that failed without a code
  (refused, closed by the server).
- `refused`: any other code (a missing table, a constraint) or database error.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from typing import Literal

from sqlalchemy.exc import DBAPIError, InterfaceError, OperationalError, SQLAlchemyError
from sqlalchemy.exc import TimeoutError as PoolTimeout

__all__ = ["StoreError", "reason_of", "store_error"]

Kind = Literal["busy", "full", "away", "refused"]

_SQLITE_BUSY = frozenset({sqlite3.SQLITE_BUSY, sqlite3.SQLITE_LOCKED})
_SQLITE_AWAY = frozenset(
    {sqlite3.SQLITE_IOERR, sqlite3.SQLITE_CANTOPEN, sqlite3.SQLITE_READONLY, sqlite3.SQLITE_PROTOCOL}
)
_PG_BUSY = frozenset({"55P03", "40001", "40P01", "53300"})
_PG_FULL = "53100"
_PG_AWAY_CLASSES = frozenset({"08", "53", "57", "58"})  # connection, resources, operator intervention, system


@dataclass(frozen=True)
class StoreError:
    """A classified database error: its `kind` and the driver's one-line `reason`."""

    kind: Kind
    reason: str

    @property
    def passes(self) -> bool:
        """Whether the error is the store's state (busy, away, full), so the same write may succeed later."""
        return self.kind != "refused"


def store_error(exc: BaseException) -> StoreError | None:
    """`exc` classified (see the module's table), or None if it is not a database error."""
    if isinstance(exc, PoolTimeout):
        return StoreError("busy", "every database connection of the service is in use")
    if not isinstance(exc, SQLAlchemyError):
        return None
    orig = getattr(exc, "orig", None)
    text = str(orig if orig is not None else exc).strip()
    return StoreError(_kind(exc, orig), text.splitlines()[0] if text else type(exc).__name__)


def reason_of(exc: BaseException) -> str:
    """The driver's one-line message, without SQLAlchemy's statement dump (any other error: its class and message)."""
    problem = store_error(exc)
    return problem.reason if problem is not None else f"{type(exc).__name__}: {exc}"


def _kind(exc: SQLAlchemyError, orig: object) -> Kind:
    code = getattr(orig, "sqlite_errorcode", None)
    if code is not None:
        primary = code & 0xFF  # an extended result code carries the primary one in its low byte
        if primary in _SQLITE_BUSY:
            return "busy"
        if primary == sqlite3.SQLITE_FULL:
            return "full"
        return "away" if primary in _SQLITE_AWAY else "refused"
    sqlstate = getattr(orig, "sqlstate", None)
    if sqlstate is not None:
        if sqlstate == _PG_FULL:
            return "full"
        if sqlstate in _PG_BUSY:
            return "busy"
        return "away" if sqlstate[:2] in _PG_AWAY_CLASSES else "refused"
    if isinstance(exc, (OperationalError, InterfaceError)):  # no code: the connection itself failed
        return "away"
    if isinstance(exc, DBAPIError) and exc.connection_invalidated:
        return "away"
    return "refused"
