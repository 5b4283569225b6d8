"""One live service shared by the API tests of this folder (tests that restart it start their own), and
the session's PostgreSQL server.

With ILCRC_TEST_DATABASE=postgresql (the second pass of scripts/test.sh), every live service of these
tests stores its runs in a new database on that server instead of a SQLite file. That pass runs the tests
marked `store` (they touch the store: a module's `pytestmark = pytest.mark.store`, or a test's own mark) but
not those marked `sqlite_file` (they read the SQLite file itself, or run on both databases by themselves,
as the in-process tests do): `-m "store and not sqlite_file"`. A new test that reads or writes runs or
studies through a service is marked `store`, so that its queries are run on PostgreSQL too.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service, use_databases
from tests.support.postgres import PostgresServer, postgres_bin, postgres_server


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    """A PostgreSQL server of this test session (Debian's `postgresql`, which scripts/test.sh installs)."""
    if postgres_bin() is None:
        pytest.fail("PostgreSQL's server is not installed: apt-get install postgresql (scripts/test.sh does)")
    with postgres_server() as server:
        yield server


@pytest.fixture(scope="session", autouse=True)
def _store_backend(request: pytest.FixtureRequest) -> Iterator[None]:
    """The database the live services use: SQLite files, or PostgreSQL when ILCRC_TEST_DATABASE says so."""
    backend = os.environ.get("ILCRC_TEST_DATABASE", "sqlite")
    if backend not in ("sqlite", "postgresql"):
        raise pytest.UsageError(f"ILCRC_TEST_DATABASE must be sqlite or postgresql, not {backend!r}")
    if backend == "postgresql":
        use_databases(request.getfixturevalue("postgres").new_database)
    yield
    use_databases(None)


@pytest.fixture(scope="session")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    with live_service(tmp_path_factory.mktemp("service"), workers=2) as svc:
        yield svc


@pytest.fixture
def api(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=CLIENT_HEADERS) as client:
        yield client
