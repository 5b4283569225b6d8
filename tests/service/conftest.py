"""One live service shared by the API tests of this folder (tests that restart it start their own)."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service


@pytest.fixture(scope="session")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    with live_service(tmp_path_factory.mktemp("service"), workers=2) as svc:
        yield svc


@pytest.fixture
def api(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=CLIENT_HEADERS) as client:
        yield client
