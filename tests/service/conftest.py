"""One live service shared by the API tests of this folder (tests that restart it start their own)."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service
from tests.support.postgres import PostgresServer, postgres_bin, postgres_server


@pytest.fixture(scope="session")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    with live_service(tmp_path_factory.mktemp("service"), workers=2) as svc:
        yield svc


@pytest.fixture
def api(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=CLIENT_HEADERS) as client:
        yield client


@pytest.fixture(scope="session")
def postgres() -> Iterator[PostgresServer]:
    """A PostgreSQL server of this test session (Debian's `postgresql`, which scripts/test.sh installs)."""
    if postgres_bin() is None:
        pytest.skip("PostgreSQL's server is not installed here: apt-get install postgresql (scripts/test.sh does)")
    with postgres_server() as server:
        yield server
