"""The operating surface in process (`TestClient(create_app(...))`, a real SQLite file, a scripted executor):
the service under a path prefix, the request log's text and level, and what /metrics counts. The same
behaviours through a real uvicorn and nginx: test_service_observability.py, tests/deploy/test_behind_nginx.py."""

from __future__ import annotations

import logging
import re
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from ilcrc.service import logs, security
from ilcrc.service.app import create_app
from ilcrc.service.jobs import JobStarted
from ilcrc.service.settings import Settings
from tests.support.api import in_process_settings
from tests.support.scripted_executor import ScriptedExecutor

pytestmark = pytest.mark.sqlite_file

WEB = Path(__file__).resolve().parents[2] / "web"
SPEC = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}
HEADERS = {"X-Requested-With": "ilcrc"}
TEXT_LINE = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z (DEBUG|INFO|WARNING|ERROR) [\w.]+ \[[\w.:-]+\] .+$")


def _client(tmp_path: Path, executor: ScriptedExecutor, **values: object) -> TestClient:
    return TestClient(
        create_app(in_process_settings(tmp_path, **values), executor=executor),
        base_url="http://testserver",
        headers=HEADERS,
    )


@pytest.fixture
def executor() -> ScriptedExecutor:
    return ScriptedExecutor()


@pytest.fixture
def prefixed(tmp_path: Path, executor: ScriptedExecutor) -> Iterator[TestClient]:
    with _client(tmp_path, executor, root_path="/ilcrc/") as client:
        yield client


def test_under_a_prefix_the_api_and_dashboard_answer_with_or_without_it(prefixed: TestClient):
    for path in ("/ilcrc/api/health", "/api/health"):  # a proxy that passes the path, and one that strips it
        assert prefixed.get(path).json()["status"] == "ok", path
    for path in ("/ilcrc/", "/"):
        page = prefixed.get(path)
        assert page.status_code == 200 and "<title>ilcrc" in page.text, path
    assert prefixed.get("/ilcrc/app.css").status_code == 200
    created = prefixed.post("/ilcrc/api/runs", json={"spec": SPEC})
    assert created.status_code == 202, created.text
    assert prefixed.get(f"/ilcrc/api/runs/{created.json()['id']}").json()["status"] == "queued"
    bare = prefixed.get("/ilcrc?view=runs", follow_redirects=False)
    assert bare.status_code == 307 and bare.headers["location"] == "/ilcrc/?view=runs"
    assert prefixed.get("/ilcrc/openapi.json").json()["servers"] == [{"url": "/ilcrc"}]
    docs = prefixed.get("/ilcrc/docs").text
    assert "/ilcrc/openapi.json" in docs, "the OpenAPI page must fetch its document under the prefix"


def test_the_dashboard_names_its_files_and_the_api_relative_to_its_page():
    """Absolute paths (`/api`, `/js/main.js`) would leave the prefix behind a proxy."""
    page = (WEB / "index.html").read_text()
    assert not re.findall(r'(?:src|href)="/(?!/)', page), "index.html names a file by an absolute path"
    api = (WEB / "js" / "api.js").read_text()
    assert "fetch(`api${path}`" in api and "`/api" not in api


def test_a_root_path_that_is_not_a_path_is_refused_with_the_field():
    with pytest.raises(ValueError, match="root_path"):
        Settings(root_path="ilcrc")
    with pytest.raises(ValueError, match="viewer_url"):
        Settings(viewer_url="/ilcrc/view/")  # the view's websocket origin must follow from it


def test_the_request_log_says_when_what_and_how_long_with_the_request_id(
    tmp_path: Path, executor: ScriptedExecutor, capsys: pytest.CaptureFixture[str]
):
    logs.configure(level="INFO", fmt="text")
    try:
        with _client(tmp_path, executor) as client:
            capsys.readouterr()
            answer = client.get("/api/runs/99", headers={"X-Request-ID": "lab-req.7"})
            client.get("/api/health")  # a probe's request: DEBUG, not at INFO
            assert answer.status_code == 404 and answer.headers["x-request-id"] == "lab-req.7"
            generated = client.get("/api/runs").headers["x-request-id"]
        lines = [line for line in capsys.readouterr().err.splitlines() if " ilcrc.requests " in line]
        assert len(lines) == 2, lines
        assert all(TEXT_LINE.match(line) for line in lines), lines
        assert re.search(r" INFO ilcrc\.requests \[lab-req\.7\] GET /api/runs/99 404 \d+\.\d ms$", lines[0])
        assert f"[{generated}] GET /api/runs 200 " in lines[1] and re.fullmatch(r"[0-9a-f]{16}", generated)

        logs.configure(level="WARNING", fmt="text")
        with _client(tmp_path, executor) as client:
            capsys.readouterr()
            client.get("/api/runs")
        assert " ilcrc.requests " not in capsys.readouterr().err, "ILCRC_LOG_LEVEL=WARNING still logs requests"
    finally:
        logging.getLogger().handlers.clear()


def _metrics(client: TestClient) -> dict[tuple[str, tuple[tuple[str, str], ...]], float]:
    text = client.get("/metrics").text
    return {
        (sample.name, tuple(sorted(sample.labels.items()))): sample.value
        for family in text_string_to_metric_families(text)
        for sample in family.samples
    }


def _settled(client: TestClient, expected: dict[str, list[int]], timeout_s: float = 20.0) -> None:
    """Wait until the job writer has stored the reported events (polling `GET /api/runs`, not the routes the
    test counts)."""
    deadline = time.monotonic() + timeout_s
    while True:
        now = {
            status: [r["id"] for r in client.get(f"/api/runs?status={status}").json()["data"]] for status in expected
        }
        if now == expected:
            return
        if time.monotonic() > deadline:
            raise AssertionError(f"runs by status {now}, not {expected}, after {timeout_s} s")
        time.sleep(0.02)


def test_metrics_count_requests_by_route_and_the_runs_by_status(tmp_path: Path, executor: ScriptedExecutor):
    with _client(tmp_path, executor) as client:
        ids = [client.post("/api/runs", json={"spec": SPEC}).json()["id"] for _ in range(3)]
        for run_id in ids:
            client.get(f"/api/runs/{run_id}")
        executor.report(JobStarted(ids[0]))
        executor.finish(ids[0])
        executor.report(JobStarted(ids[1]))
        _settled(client, {"done": [ids[0]], "running": [ids[1]], "queued": [ids[2]]})
        client.get("/api/runs/12345")
        for path in ("/api/no-such-path/1", "/api/no-such-path/2"):  # the fallback's 404s: one series
            client.get(path)
        got = _metrics(client)
    route = (("method", "GET"), ("route", "/api/runs/{run_id}"))
    assert got["ilcrc_http_requests_total", (*route, ("status", "200"))] == 3
    assert got["ilcrc_http_requests_total", (*route, ("status", "404"))] == 1
    assert got["ilcrc_http_requests_total", (("method", "POST"), ("route", "/api/runs"), ("status", "202"))] == 3
    assert got["ilcrc_http_requests_total", (("method", "GET"), ("route", "unrouted"), ("status", "404"))] == 2
    assert got["ilcrc_http_request_duration_seconds_count", route] == 4
    assert got["ilcrc_http_request_duration_seconds_bucket", (("le", "+Inf"), *route)] == 4
    runs = {labels[0][1]: value for (name, labels), value in got.items() if name == "ilcrc_runs"}
    assert runs == {"queued": 1, "running": 1, "done": 1, "failed": 0, "cancelled": 0}
    assert got["ilcrc_queue_length", ()] == 1 and got["ilcrc_workers_busy", ()] == 1 and got["ilcrc_workers", ()] == 1


def test_the_viewer_url_lets_its_own_origin_open_the_view_and_no_other():
    """Behind a proxy the view's page comes from ILCRC_VIEWER_URL: its websocket's Origin is that URL's."""
    policy = security.viewer_policy(
        Settings(viewer_url="https://lab.example/ilcrc/view/", allowed_hosts=["lab.example"])
    )
    assert policy.allows("https://lab.example")
    assert not policy.allows("https://evil.example") and not policy.allows("http://lab.example")
    assert not security.viewer_policy(Settings()).allows("https://lab.example")
