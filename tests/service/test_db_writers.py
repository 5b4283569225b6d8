"""The write sessions of one process on a SQLite file (`service/db.py`): they queue for the write lock in the
process and every one of them commits; a writer that ends any way (commit, an exception, a session closed with
its transaction open, a lock SQLite refused) lets the next one in at once."""

from __future__ import annotations

import sqlite3
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from sqlalchemy import text
from sqlalchemy.exc import OperationalError

from ilcrc.service.db import Sessions, make_engine, make_sessions

pytestmark = pytest.mark.sqlite_file

PATIENT_MS = 30_000
"""A busy timeout far past every wait below: a writer left holding the lock would show as a 30 s wait."""
AT_ONCE_S = 10.0
"""A generous ceiling for a write that nothing holds up (milliseconds on a calm machine)."""


def _sessions(path: Path, busy_timeout_ms: int = PATIENT_MS) -> Sessions:
    sessions = make_sessions(make_engine(f"sqlite:///{path}", busy_timeout_ms=busy_timeout_ms))
    with sessions.write() as session:
        session.execute(text("CREATE TABLE IF NOT EXISTS counted (n INTEGER NOT NULL)"))
        session.commit()
    return sessions


def _count_and_add(sessions: Sessions) -> int:
    """A read, then a write that depends on it, in one transaction (as a POST's active-run count is)."""
    with sessions.write() as session:
        n = session.execute(text("SELECT count(*) FROM counted")).scalar_one()
        time.sleep(0.002)  # the transaction stays open a moment: the writers overlap
        session.execute(text("INSERT INTO counted (n) VALUES (:n)"), {"n": n})
        session.commit()
        return int(n)


def _timed_write(sessions: Sessions) -> float:
    t0 = time.monotonic()
    _count_and_add(sessions)
    return time.monotonic() - t0


def test_sixteen_threads_of_writers_each_commit_every_write_in_turn(tmp_path: Path) -> None:
    sessions = _sessions(tmp_path / "w.db", busy_timeout_ms=2_000)
    with ThreadPoolExecutor(16) as pool:
        seen = list(pool.map(lambda _: _count_and_add(sessions), range(160)))
    assert sorted(seen) == list(range(160)), "each write saw every one committed before it, and none other"
    sessions.engine.dispose()


def test_a_writer_that_raises_or_leaves_its_transaction_open_lets_the_next_in_at_once(tmp_path: Path) -> None:
    sessions = _sessions(tmp_path / "w.db")
    with pytest.raises(RuntimeError), sessions.write() as session:
        session.execute(text("INSERT INTO counted (n) VALUES (-1)"))
        raise RuntimeError("a route that fails mid-transaction")
    with sessions.write() as session:  # closed with its transaction open: rolled back
        session.execute(text("INSERT INTO counted (n) VALUES (-2)"))
    connection = sessions.engine.connect().execution_options(ilcrc_write=True)
    connection.begin()
    connection.execute(text("INSERT INTO counted (n) VALUES (-3)"))
    connection.close()  # given back to the pool in its transaction
    with ThreadPoolExecutor(1) as other:  # another thread, as the next request is
        waited = other.submit(_timed_write, sessions).result()
    assert waited < AT_ONCE_S, f"the next writer waited {waited:.1f} s: a writer that ended still held the lock"
    with sessions.read() as session:
        assert session.execute(text("SELECT n FROM counted")).scalars().all() == [0]
    sessions.engine.dispose()


def test_a_lock_sqlite_refused_is_the_store_error_and_the_next_writer_goes_in_once_it_is_free(
    tmp_path: Path,
) -> None:
    path = tmp_path / "w.db"
    sessions = _sessions(path, busy_timeout_ms=200)
    other = sqlite3.connect(path, isolation_level=None)  # another program, holding the write lock
    other.execute("BEGIN EXCLUSIVE")
    with pytest.raises(OperationalError, match="database is locked"):
        _count_and_add(sessions)
    other.execute("ROLLBACK")
    other.close()
    done = threading.Event()
    threading.Thread(target=lambda: (_count_and_add(sessions), done.set()), daemon=True).start()
    assert done.wait(AT_ONCE_S), "the writer after a refused lock did not get in"
    sessions.engine.dispose()
