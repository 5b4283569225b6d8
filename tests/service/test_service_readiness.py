"""/api/ready on PostgreSQL: a real service on its own throwaway server, which the test then stops, as a
database host that goes down: readiness fails (503) with the driver's reason, liveness stays, and /metrics
counts the database errors."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import httpx
import psycopg
import pytest
from prometheus_client.parser import text_string_to_metric_families

from tests.support.live_server import free_port, serve_command, service_env, start_service, use_databases
from tests.support.postgres import postgres_bin, postgres_server

# starts its own PostgreSQL server: left out of the PostgreSQL pass
# slow, left out of --quick: a PostgreSQL server that goes away
pytestmark = [pytest.mark.sqlite_file, pytest.mark.slow]


def _stop_server(url: str) -> None:
    """Stop the server behind `url` now (SIGINT to its postmaster: the fast shutdown, connections cut)."""
    with psycopg.connect(url.replace("postgresql+psycopg://", "postgresql://"), autocommit=True) as connection:
        data = connection.execute("SHOW data_directory").fetchone()[0]
    pid = int((Path(data) / "postmaster.pid").read_text().split()[0])
    os.kill(pid, signal.SIGINT)
    deadline = time.monotonic() + 30
    while Path(data, "postmaster.pid").exists():
        assert time.monotonic() < deadline, "PostgreSQL did not stop within 30 s"
        time.sleep(0.1)


def _database_errors(base: str) -> float:
    text = httpx.get(f"{base}/metrics", timeout=10).text
    return sum(
        sample.value
        for family in text_string_to_metric_families(text)
        for sample in family.samples
        if sample.name == "ilcrc_database_errors_total"
    )


@pytest.mark.skipif(postgres_bin() is None, reason="needs Debian's postgresql (scripts/test.sh installs it)")
def test_ready_fails_when_the_postgresql_server_goes_away(tmp_path: Path):
    with postgres_server() as server:
        url = server.new_database()
        use_databases(lambda: url)  # this test's own server, which it stops (not the session's)
        try:
            svc = start_service(tmp_path, workers=1)
        finally:
            use_databases(None)
        try:
            assert "database postgresql" in svc.log()
            ready = httpx.get(f"{svc.url}/api/ready", timeout=10)
            assert ready.status_code == 200 and ready.json()["database"]["ok"], ready.text
            assert _database_errors(svc.url) == 0
            _stop_server(url)
            gone = httpx.get(f"{svc.url}/api/ready", timeout=10)
            assert gone.status_code == 503, gone.text
            reason = gone.json()["database"]["reason"]
            assert gone.json()["database"]["ok"] is False and ("connect" in reason or "terminat" in reason), reason
            assert gone.json()["workers"]["ok"] is True, "the workers do not need the database to be alive"
            assert httpx.get(f"{svc.url}/api/health", timeout=10).status_code == 200
            assert _database_errors(svc.url) >= 1
            # the shutdown waits for the store for its drain time only (it hung, SIGKILLed after 60 s)
            assert svc.stop(timeout=30) == -signal.SIGTERM, svc.log()[-2000:]
            assert "Application shutdown complete" in svc.log()
        finally:
            svc.stop()


def test_a_database_server_that_never_answers_ends_the_start_after_the_wait():
    """A PostgreSQL container still starting is waited for (ILCRC_DATABASE_WAIT_S); one that never comes up
    ends the start with the driver's reason and exit status 2 (so `restart: on-failure:5` gives up)."""
    url = f"postgresql+psycopg://ilcrc@127.0.0.1:{free_port()}/ilcrc"  # nothing listens there
    cmd = serve_command(port=free_port(), viewer_port=free_port(), db_path=None, workers=1)
    started = time.monotonic()
    done = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        timeout=120,
        env=service_env({"ILCRC_DATABASE_URL": url, "ILCRC_DATABASE_WAIT_S": "3"}),
    )
    waited = time.monotonic() - started
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[-1].startswith("ilcrc serve: cannot use the database postgresql+psycopg://ilcrc@127.0.0.1:"), lines
    assert "refused" in lines[-1].lower(), lines[-1]
    assert any("does not answer yet" in line and " WARNING " in line for line in lines[:-1]), lines
    assert waited >= 3, f"gave up after {waited:.1f} s, before ILCRC_DATABASE_WAIT_S"
