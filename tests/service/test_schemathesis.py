"""Property tests of the API from its own OpenAPI document (schemathesis): no input gives a 5xx, and every
answer matches the schema the service publishes.

The service is a real `ilcrc serve` with its own SQLite file and one finished run (id 1), so that generated
ids sometimes name a run that exists. Bounded: 25 examples per operation, a 15 s deadline per example (the
2 cores are shared; an answer normally takes milliseconds), no example database; about a minute in all,
valid and invalid requests.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis import GenerationMode
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import response_schema_conformance

from tests.support.api import DEFAULT_SPEC, wait_status
from tests.support.live_server import LiveService, live_service

# store: every route fuzzed, the store's among them; slow, left out of --quick: a service of its own, a minute
pytestmark = [pytest.mark.store, pytest.mark.slow]

# The service is adding CSRF-style protection: a state-changing request must carry this header (or a JSON
# content type, which schemathesis sends with every JSON body).
HEADERS = {"X-Requested-With": "ilcrc"}
REQUEST_TIMEOUT_S = 30.0


@pytest.fixture(scope="module")
def fuzzed_service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    """A service of its own (generated DELETEs and PATCHes must not change the shared one), with one run."""
    with live_service(Path(tmp_path_factory.mktemp("schemathesis")), workers=1) as svc:
        spec = {**DEFAULT_SPEC, "trials": 3, "axes": {"x": {}}}
        created = httpx.post(f"{svc.url}/api/runs", json={"spec": spec}, headers=HEADERS, timeout=30)
        assert created.status_code == 202, created.text
        wait_status(svc.url, created.json()["id"], {"done"}, timeout=60)
        yield svc


@pytest.fixture(scope="module")
def api_schema(fuzzed_service: LiveService) -> schemathesis.BaseSchema:
    """The OpenAPI document the live service serves at /openapi.json."""
    return schemathesis.openapi.from_url(f"{fuzzed_service.url}/openapi.json", timeout=REQUEST_TIMEOUT_S)


def _operations() -> list[Any]:
    """One pytest param per operation of the app's OpenAPI document and kind of request (valid, invalid),
    computed without starting anything; the document fuzzed is the one the live service serves. An
    operation with neither parameters nor a body has no invalid request."""
    from ilcrc.service.app import create_app
    from ilcrc.service.settings import Settings

    paths = create_app(Settings(database_url="sqlite:///:memory:", viewer_port=None)).openapi()["paths"]
    params = []
    for path, item in sorted(paths.items()):
        for method, operation in item.items():
            modes = [GenerationMode.POSITIVE]
            if operation.get("parameters") or operation.get("requestBody"):
                modes.append(GenerationMode.NEGATIVE)
            for mode in modes:
                kind = "valid" if mode == GenerationMode.POSITIVE else "invalid"
                params.append(pytest.param(method.upper(), path, mode, id=f"{method.upper()} {path} {kind}"))
    return params


# schemathesis.pytest.from_fixture (its lazy `@schema.parametrize()`) fails on this pytest: it sets
# `request.node._nodeid`, which pytest 9 no longer has. So the operations are parametrized here and each
# is fuzzed with its strategy, `operation.as_strategy()`, under Hypothesis's own `@given`.
@pytest.mark.parametrize(("method", "path", "mode"), _operations())
def test_no_input_is_a_server_error_and_every_answer_fits_the_schema(
    api_schema: schemathesis.BaseSchema, method: str, path: str, mode: GenerationMode
) -> None:
    """Requests valid by the schema, and requests that break it (for which a 4xx is expected)."""
    operation = api_schema[path][method]

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(
        max_examples=25,
        deadline=15_000,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )
    def fuzz(case: schemathesis.Case) -> None:
        case.call_and_validate(
            headers=HEADERS, timeout=REQUEST_TIMEOUT_S, checks=[not_a_server_error, response_schema_conformance]
        )

    fuzz()
