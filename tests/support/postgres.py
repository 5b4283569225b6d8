"""A throwaway PostgreSQL server for tests: its own cluster in a temporary folder, on a free loopback port.

Usage:

    with postgres_server() as pg:
        url = pg.new_database()        # "postgresql+psycopg://ilcrc@127.0.0.1:<port>/<fresh name>"
        pg.stop()                      # an outage: `pg_ctl stop -m fast` (clients are disconnected)
        pg.start()                     # back on the same port, with the same databases

Debian's `postgresql` package provides the server (`scripts/test.sh` installs it). The server cannot run
as root, so when the tests do, the cluster belongs to the `postgres` user the package creates. Trust
authentication on loopback only; fsync off (a test cluster holds nothing worth a crash-safe write).
"""

from __future__ import annotations

import glob
import itertools
import os
import pwd
import shutil
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from tests.support.live_server import free_port

__all__ = ["PostgresServer", "postgres_bin", "postgres_server"]

_USER = "ilcrc"


def postgres_bin() -> Path | None:
    """The folder of Debian's PostgreSQL server programs (the newest installed), or None."""
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/postgres"), key=lambda p: int(Path(p).parts[-3]))
    return Path(found[-1]).parent if found else None


@dataclass
class PostgresServer:
    """A running cluster: `port`, fresh databases from `new_database()`, and `stop()`/`start()`."""

    port: int
    _ctl: list[str] = field(default_factory=list)
    """pg_ctl with its data folder, log and options (as `postgres` when the tests run as root)."""
    _names: Iterator[int] = field(default_factory=itertools.count)

    def stop(self) -> None:
        """`pg_ctl stop -m fast`: open transactions are rolled back and every client is disconnected."""
        stop = [*self._ctl, "-m", "fast", "-w", "-t", "60", "stop"]
        subprocess.run(stop, check=True, capture_output=True, timeout=90)

    def start(self) -> None:
        """Start the stopped server again (RuntimeError with its output if it does not come up)."""
        try:
            subprocess.run([*self._ctl, "-w", "-t", "60", "start"], check=True, capture_output=True, timeout=90)
        except subprocess.CalledProcessError as exc:
            raise RuntimeError(f"PostgreSQL did not start again: {exc.stderr.decode()}") from None

    def url(self, database: str = "postgres") -> str:
        return f"postgresql+psycopg://{_USER}@127.0.0.1:{self.port}/{database}"

    def new_database(self) -> str:
        """The URL of a new, empty database on this server."""
        import psycopg

        name = f"test_{next(self._names)}"
        with psycopg.connect(f"postgresql://{_USER}@127.0.0.1:{self.port}/postgres", autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)


@contextmanager
def postgres_server() -> Iterator[PostgresServer]:
    """Start a cluster in a new temporary folder (its own, since pytest's are private to the test user);
    RuntimeError with the server's log if it does not come up."""
    bindir = postgres_bin()
    if bindir is None:
        raise RuntimeError("PostgreSQL's server is not installed (Debian: apt-get install postgresql)")
    folder = Path(tempfile.mkdtemp(prefix="ilcrc-pg-"))
    data, sockets, log = folder / "pgdata", folder / "pgsock", folder / "postgres.log"
    sockets.mkdir()
    as_user = _run_as()
    if as_user:
        owner = pwd.getpwnam("postgres")
        for path in (folder, sockets):
            os.chown(path, owner.pw_uid, owner.pw_gid)
    run = lambda *args: subprocess.run([*as_user, *map(str, args)], check=True, capture_output=True, timeout=120)  # noqa: E731
    run(bindir / "initdb", "-D", data, "-U", _USER, "--auth=trust", "-E", "UTF8", "--no-sync")
    port = free_port()
    options = f"-p {port} -k {sockets} -c listen_addresses=127.0.0.1 -c fsync=off -c max_connections=200"
    ctl = (bindir / "pg_ctl", "-D", data, "-l", log, "-o", options)
    try:
        run(*ctl, "-w", "-t", "60", "start")
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"PostgreSQL did not start: {exc.stderr.decode()}\n{_read(log)}") from None
    try:
        yield PostgresServer(port, [*as_user, *map(str, ctl)])
    finally:
        subprocess.run([*as_user, *map(str, ctl), "-m", "immediate", "stop"], capture_output=True, timeout=60)
        shutil.rmtree(folder, ignore_errors=True)


def _run_as() -> list[str]:
    """The command prefix that runs the server's programs as `postgres` when the tests run as root."""
    return ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []


def _read(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""
