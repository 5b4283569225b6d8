"""The API's answers at its edges (issue 25): methods a path does not take, TRACE, the OpenAPI document's error
answers and CSV export, the spec's schema against what the service accepts, a body that is not UTF-8, and an
unexpected error or a statement the database refuses: each a JSON answer, on a connection that stays open.

Against the shared live service where the answer is the service's; the unexpected errors on a real uvicorn
serving the app with two extra routes that fail on purpose (nothing else of the app can be made to fail so).
"""

from __future__ import annotations

import http.client
import json
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import jsonschema_rs
import pytest
import uvicorn
from fastapi import Request
from sqlalchemy import text

from ilcrc.service.app import create_app
from ilcrc.service.settings import Settings
from tests.support.api import DEFAULT_SPEC
from tests.support.live_server import free_port
from tests.support.scripted_executor import ScriptedExecutor

QUICK_SPEC = {**DEFAULT_SPEC, "trials": 2, "axes": {"x": {}}}


@pytest.mark.parametrize(
    ("path", "allow"),
    [
        ("/runs/1/cancel", "OPTIONS, POST"),
        ("/runs", "GET, OPTIONS, POST"),
        ("/runs/1", "DELETE, GET, OPTIONS, PATCH"),
        ("/sweeps/1/cancel", "OPTIONS, POST"),
    ],
)
def test_options_answers_the_methods_of_the_path(api, path, allow):
    response = api.options(path)
    assert response.status_code == 204, response.text
    assert response.headers["allow"] == allow
    assert "access-control-allow-origin" not in response.headers  # no cross-origin preflight is granted


@pytest.mark.parametrize(
    ("method", "path", "allow"),
    [
        ("GET", "/runs/1/cancel", "OPTIONS, POST"),
        ("TRACE", "/runs", "GET, OPTIONS, POST"),
        ("TRACE", "/health", "GET, OPTIONS"),
        ("PUT", "/runs/1", "DELETE, GET, OPTIONS, PATCH"),
    ],
)
def test_a_method_the_path_does_not_take_is_405_naming_the_ones_it_does(api, method, path, allow):
    response = api.request(method, path)
    assert response.status_code == 405, response.text
    assert response.headers["allow"] == allow
    assert response.json()["detail"] == f"{method} is not a method of /api{path}; it takes {allow}"


def test_trace_without_the_mutation_headers_is_405_not_403(service):
    response = httpx.request("TRACE", f"{service.url}/api/runs", timeout=30)
    assert response.status_code == 405 and response.headers["allow"] == "GET, OPTIONS, POST", response.text


def test_an_api_path_that_does_not_exist_is_a_json_404(api):
    response = api.get("/no/such/thing")
    assert response.status_code == 404 and response.headers["content-type"] == "application/json"
    assert "/api/no/such/thing" in response.json()["detail"]


def test_a_json_body_that_is_not_utf8_is_422_naming_the_body(service):
    body = '{"spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}, "name": "café"}'
    response = httpx.post(
        f"{service.url}/api/runs",
        content=body.encode("latin-1"),
        headers={"content-type": "application/json"},
        timeout=30,
    )
    assert response.status_code == 422, response.text
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body"] and "not UTF-8" in error["msg"], error


# ---------------------------------------------------------------------------------------------------------
# The OpenAPI document


@pytest.fixture(scope="module")
def document() -> dict[str, Any]:
    return create_app(Settings(database_url="sqlite:///:memory:", viewer_port=None)).openapi()


def test_the_document_declares_the_error_answers(document):
    cancel = document["paths"]["/api/runs/{run_id}/cancel"]["post"]["responses"]
    assert {"400", "401", "403", "404", "409", "413", "415", "503", "507"} <= set(cancel)
    read = document["paths"]["/api/runs/{run_id}"]["get"]["responses"]
    assert {"400", "404", "503"} <= set(read) and "409" not in read and "403" not in read
    problem = cancel["409"]["content"]["application/json"]["schema"]
    assert problem == {"$ref": "#/components/schemas/Problem"}
    assert document["components"]["schemas"]["Problem"]["required"] == ["detail"]


def test_the_document_declares_the_csv_export(document):
    content = document["paths"]["/api/runs/{run_id}/export"]["get"]["responses"]["200"]["content"]
    assert set(content) == {"text/csv", "application/json"}


def _fits(document: dict[str, Any], body: Any) -> bool:
    """Whether `body` fits the document's schema of POST /api/runs."""
    schema = {"$ref": "#/components/schemas/RunCreate", "components": document["components"]}
    return bool(jsonschema_rs.validator_for(schema).is_valid(body))


@pytest.mark.parametrize(
    ("body", "fits"),
    [
        ({"spec": {}}, False),
        ({"spec": {"trials": 3}}, False),
        ({"spec": {**QUICK_SPEC, "colour": "red"}}, False),
        ({"spec": {**QUICK_SPEC, "trials": 0}}, False),
        ({"spec": QUICK_SPEC}, True),
        ({"spec": {**QUICK_SPEC, "weights": {"q1": 1.0, "q2": 0.1, "r": 1.0}}, "name": "w"}, True),
    ],
    ids=["empty-spec", "no-scheme", "unknown-field", "no-trials", "quick", "weights"],
)
def test_the_spec_schema_and_the_service_agree(api, document, body, fits):
    assert _fits(document, body) is fits
    response = api.post("/runs", json=body)
    assert response.status_code == (202 if fits else 422), response.text


# ---------------------------------------------------------------------------------------------------------
# Unexpected errors


@pytest.fixture(scope="module")
def failing_app(tmp_path_factory: pytest.TempPathFactory) -> Iterator[int]:
    """The app on a real uvicorn (a SQLite file, no workers) with a route that raises and one whose SQL the
    database refuses; its port."""
    folder = Path(tmp_path_factory.mktemp("failing"))
    settings = Settings(database_url=f"sqlite:///{folder / 'ilcrc.db'}", viewer_port=None, solutions_dir=folder)
    app = create_app(settings, executor=ScriptedExecutor())

    @app.get("/api/test/raises")
    def raises() -> None:
        raise RuntimeError("a bug")

    @app.get("/api/test/bad-sql")
    def bad_sql(request: Request) -> None:
        with request.app.state.sessions.read() as session:
            session.execute(text("SELECT * FROM no_such_table"))

    for _ in range(2):  # both before the /api fallback and the static files
        app.router.routes.insert(0, app.router.routes.pop())
    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="critical"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 30
    while not server.started:
        assert thread.is_alive() and time.monotonic() < deadline, "uvicorn did not start"
        time.sleep(0.05)
    yield port
    server.should_exit = True
    thread.join(timeout=30)


@pytest.mark.parametrize(
    ("path", "says"),
    [("/api/test/raises", "unexpected error in the service (RuntimeError)"), ("/api/test/bad-sql", "refused")],
)
def test_an_unexpected_error_is_a_json_500_and_the_connection_stays_open(failing_app, path, says):
    connection = http.client.HTTPConnection("127.0.0.1", failing_app, timeout=30)
    try:
        connection.request("GET", path)
        sock = connection.sock
        response = connection.getresponse()
        body = response.read()
        assert response.status == 500 and response.getheader("content-type") == "application/json", body
        assert says in json.loads(body)["detail"]
        connection.request("GET", "/api/health")
        health = connection.getresponse()
        health.read()
        assert health.status == 200 and connection.sock is sock, "the connection was closed after the 500"
    finally:
        connection.close()


# ---------------------------------------------------------------------------------------------------------
# Security headers (the dashboard's working under its policy is tests/browser/test_csp.py)


@pytest.mark.parametrize(
    ("path", "headers", "status"),
    [
        ("/", {}, 200),
        ("/js/main.js", {}, 200),
        ("/api/runs", {}, 200),
        ("/api/no/such/thing", {}, 404),
        ("/api/runs", {"Host": "evil.example"}, 400),
    ],
    ids=["dashboard", "script", "api", "api-404", "host-refused"],
)
def test_every_answer_carries_the_security_headers(service, path, headers, status):
    response = httpx.get(f"{service.url}{path}", headers=headers, timeout=30)
    assert response.status_code == status, response.text[:200]
    policy = response.headers["content-security-policy"]
    assert "script-src 'self';" in policy and "frame-ancestors 'self'" in policy, policy
    assert "default-src 'self'" in policy and "object-src 'none'" in policy
    assert response.headers["x-frame-options"] == "SAMEORIGIN"
    assert response.headers["x-content-type-options"] == "nosniff"
    assert response.headers["referrer-policy"] == "same-origin"


def test_the_policy_frames_the_3d_view_on_the_hosts_port_and_the_docs_keep_their_cdn(service):
    for host in ("127.0.0.1", "localhost"):
        policy = httpx.get(f"{service.url}/", headers={"Host": f"{host}:{service.port}"}, timeout=30).headers
        assert f"frame-src {host}:{service.viewer_port};" in policy["content-security-policy"], policy
    docs = httpx.get(f"{service.url}/docs", timeout=30)
    assert docs.status_code == 200 and docs.headers["content-security-policy"] == "frame-ancestors 'self'"
