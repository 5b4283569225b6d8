"""Start a real `ilcrc serve` subprocess on free loopback ports with its own SQLite file.

Usage (Playwright or API tests):

    from tests.support.live_server import live_service

    def test_something(tmp_path):
        with live_service(tmp_path, workers=2) as svc:
            httpx.get(f"{svc.url}/api/health")      # svc.url == "http://127.0.0.1:<port>"
            ...                                     # svc.viewer_port, svc.db_path, svc.proc

`live_service` waits until `/api/health` answers (or raises `RuntimeError` with the server's log),
and stops the server on exit. `svc.stop()` (SIGTERM, then SIGKILL) and `svc.kill()` (SIGKILL at once)
may also be called inside the block; starting a second service on the same `db_path` is how a
restart is tested. The server's output goes to `svc.log_path`. `env` adds environment variables
(`{"ILCRC_API_TOKEN": ...}`); the caller's own ILCRC_* settings are not inherited, only PYTHONPATH
and the like.

`database_url` stores the service's runs in that database (a PostgreSQL URL) instead of a SQLite file;
`use_databases(factory)` makes every service started without a `db_path` use a new database from
`factory()` (a URL) instead of a SQLite file: how the service tests run a second time on PostgreSQL
(tests/service/conftest.py). Tests that read the SQLite file itself are marked `sqlite_file`; a test that
needs PostgreSQL in either pass gives its `database_url`.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import httpx

__all__ = [
    "LiveService",
    "free_port",
    "live_service",
    "serve_command",
    "service_env",
    "start_service",
    "use_databases",
]

_READY_TIMEOUT_S = 180.0
"""A generous ceiling: on a machine busy with other work the service's imports alone took 28 s once."""
_NOT_INHERITED = (
    "ILCRC_DATABASE_URL",
    "ILCRC_SOLUTIONS",
    "ILCRC_API_TOKEN",
    "ILCRC_ALLOWED_HOSTS",
    "ILCRC_ALLOWED_ORIGINS",
    "ILCRC_URL",
    "ILCRC_DASK_SCHEDULER",
)


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@dataclass
class LiveService:
    """A running `ilcrc serve` process: its base URL, ports, database file and log."""

    url: str
    port: int
    viewer_port: int
    db_path: Path
    log_path: Path
    proc: subprocess.Popen[bytes]
    database_url: str

    def log(self) -> str:
        """Everything the server printed so far."""
        return self.log_path.read_text(errors="replace")

    def stop(self, timeout: float = 60.0) -> int:
        """SIGTERM and wait (SIGKILL after `timeout` seconds); the exit code (-SIGTERM after a clean
        shutdown too: uvicorn re-raises the signal once it has shut down)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        return self.proc.wait()

    def kill(self) -> int:
        """SIGKILL at once (a crash of the service process), then wait; the exit code."""
        if self.proc.poll() is None:
            self.proc.kill()
        return self.proc.wait()


def serve_command(
    *,
    port: int,
    viewer_port: int,
    db_path: Path | None,
    host: str = "127.0.0.1",
    workers: int = 2,
    extra_args: tuple[str, ...] = (),
) -> list[str]:
    """The command line of `ilcrc serve` on these ports and SQLite file (None: ILCRC_DATABASE_URL), run by
    this interpreter."""
    database = [] if db_path is None else ["--db", str(db_path)]
    return [
        sys.executable,
        "-m",
        "ilcrc.cli",
        "serve",
        "--host",
        host,
        "--port",
        str(port),
        "--viewer-port",
        str(viewer_port),
        *database,
        "--workers",
        str(workers),
        *extra_args,
    ]


def service_env(extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """This process's environment without its ILCRC_* settings, plus `extra`."""
    return {k: v for k, v in os.environ.items() if k not in _NOT_INHERITED} | dict(extra or {})


_databases: list[Callable[[], str]] = []


def use_databases(factory: Callable[[], str] | None) -> None:
    """Services started without `db_path` get a new database from `factory()` (None: a SQLite file)."""
    _databases[:] = [] if factory is None else [factory]


def start_service(
    tmp_path: Path,
    *,
    workers: int = 2,
    db_path: Path | None = None,
    database_url: str | None = None,
    extra_args: tuple[str, ...] = (),
    env: Mapping[str, str] | None = None,
) -> LiveService:
    """Start `python -m ilcrc.cli serve` on free ports and wait for `/api/health` (see module docstring)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    port, viewer_port = free_port(), free_port()
    log_path = tmp_path / f"serve-{port}.log"
    extra = dict(env or {})
    if database_url is None and db_path is None and _databases:
        database_url = _databases[0]()
    if database_url is not None:
        url, file = database_url, None
        extra |= {"ILCRC_DATABASE_URL": url, "ILCRC_SOLUTIONS_DIR": str(tmp_path / "solutions")}
    else:
        file = db_path or tmp_path / "ilcrc.db"
        url = f"sqlite:///{file}"
    cmd = serve_command(port=port, viewer_port=viewer_port, db_path=file, workers=workers, extra_args=extra_args)
    with log_path.open("wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=service_env(extra))
    svc = LiveService(f"http://127.0.0.1:{port}", port, viewer_port, file or tmp_path / "ilcrc.db", log_path, proc, url)
    _wait_ready(svc)
    return svc


@contextmanager
def live_service(
    tmp_path: Path,
    *,
    workers: int = 2,
    db_path: Path | None = None,
    database_url: str | None = None,
    extra_args: tuple[str, ...] = (),
    env: Mapping[str, str] | None = None,
) -> Iterator[LiveService]:
    """`start_service(...)` as a context manager that stops the server on exit."""
    svc = start_service(
        tmp_path, workers=workers, db_path=db_path, database_url=database_url, extra_args=extra_args, env=env
    )
    try:
        yield svc
    finally:
        svc.stop()


def _wait_ready(svc: LiveService) -> None:
    deadline = time.monotonic() + _READY_TIMEOUT_S
    with httpx.Client(timeout=1.0) as client:  # one client: `httpx.get` builds a TLS context each call
        while time.monotonic() < deadline:
            if svc.proc.poll() is not None:
                raise RuntimeError(f"ilcrc serve exited with {svc.proc.returncode}:\n{svc.log()}")
            try:
                if client.get(f"{svc.url}/api/health").status_code == 200:
                    return
            except httpx.TransportError:
                pass
            time.sleep(0.1)
    svc.kill()
    raise RuntimeError(f"ilcrc serve did not answer /api/health within {_READY_TIMEOUT_S} s:\n{svc.log()}")
