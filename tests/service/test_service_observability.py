"""A real `ilcrc serve` as a lab's IT runs it: started on a database the previous version made (it logs each
migration step), logging JSON (ILCRC_LOG_FORMAT=json), scraped by Prometheus (/metrics) and probed by a
container's HEALTHCHECK (/api/ready), which fails once the database is gone while liveness (/api/health)
stays."""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from alembic import command
from alembic.script import ScriptDirectory
from prometheus_client.parser import text_string_to_metric_families

from ilcrc.service.db import alembic_config, make_engine, migration_connection
from ilcrc.service.settings import Settings
from tests.support.api import wait_status
from tests.support.live_server import LiveService, live_service

# starts on a SQLite file the previous version made, and removes it
# slow, left out of --quick: live services on old databases
pytestmark = [pytest.mark.sqlite_file, pytest.mark.slow]

QUICK = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"z": {}}}
TIME = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z$")


def _revisions() -> tuple[str, str]:
    """(this version's newest revision, the one before it)."""
    script = ScriptDirectory.from_config(alembic_config(Settings().migrations_dir))
    head = script.get_revision(script.get_current_head())
    return head.revision, str(head.down_revision)


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    folder = tmp_path_factory.mktemp("observed")
    engine = make_engine(f"sqlite:///{folder / 'ilcrc.db'}")
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, _revisions()[1])  # what the previous version left
    engine.dispose()
    env = {"ILCRC_LOG_FORMAT": "json", "ILCRC_LOG_LEVEL": "INFO"}
    with live_service(folder, workers=1, db_path=folder / "ilcrc.db", env=env) as svc:
        yield svc


def _records(svc: LiveService) -> list[dict]:
    """The log's JSON records (viser's banner on standard output is not one)."""
    return [json.loads(line) for line in svc.log().splitlines() if line.startswith("{")]


def test_the_start_logs_each_migration_step_it_takes(service: LiveService):
    head, previous = _revisions()
    messages = [(r["logger"], r["message"]) for r in _records(service)]
    steps = [m for logger, m in messages if logger == "alembic.runtime.migration"]
    assert [m.split(",")[0] for m in steps] == [f"Running upgrade {previous} -> {head}"], messages
    assert ("ilcrc.service.serve", f"database sqlite:///{service.db_path}: upgraded from {previous} to {head}") in (
        messages
    )


def test_every_log_line_is_a_json_record_and_a_request_names_its_id_route_status_and_time(service: LiveService):
    created = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK}, headers={"X-Request-ID": "lab-1"}, timeout=30)
    assert created.status_code == 202 and created.headers["x-request-id"] == "lab-1"
    wait_status(service.url, created.json()["id"], {"done"}, timeout=120)
    lines = [line for line in service.log().splitlines() if line.startswith(("{", "20"))]
    assert lines and all(line.startswith("{") for line in lines), "a log line that is not JSON"
    records = _records(service)
    for record in records:
        assert {"time", "level", "logger", "request_id", "message"} <= set(record), record
        assert TIME.match(record["time"]) and record["level"] in ("DEBUG", "INFO", "WARNING", "ERROR"), record
    (post,) = [r for r in records if r["request_id"] == "lab-1"]
    assert post["logger"] == "ilcrc.requests" and post["level"] == "INFO"
    assert (post["method"], post["path"], post["status"]) == ("POST", "/api/runs", 202)
    assert isinstance(post["duration_ms"], float) and post["duration_ms"] > 0
    assert not [r for r in records if r.get("path") == "/api/health"], "probes are logged at DEBUG only"


def _samples(svc: LiveService) -> dict[tuple[str, tuple[tuple[str, str], ...]], float]:
    scraped = httpx.get(f"{svc.url}/metrics", timeout=10)
    assert scraped.status_code == 200 and scraped.headers["content-type"].startswith("text/plain")
    return {
        (sample.name, tuple(sorted(sample.labels.items()))): sample.value
        for family in text_string_to_metric_families(scraped.text)
        for sample in family.samples
    }


def test_prometheus_reads_requests_by_route_and_runs_by_status(service: LiveService):
    run_id = httpx.post(f"{service.url}/api/runs", json={"spec": QUICK}, timeout=30).json()["id"]
    wait_status(service.url, run_id, {"done"}, timeout=120)
    before = _samples(service)
    for _ in range(3):
        assert httpx.get(f"{service.url}/api/runs/{run_id}/metrics", timeout=10).status_code == 200
    after = _samples(service)
    series = (
        "ilcrc_http_requests_total",
        (("method", "GET"), ("route", "/api/runs/{run_id}/metrics"), ("status", "200")),
    )
    assert after[series] - before.get(series, 0) == 3
    latency = (
        "ilcrc_http_request_duration_seconds_count",
        (("method", "GET"), ("route", "/api/runs/{run_id}/metrics")),
    )
    assert after[latency] - before.get(latency, 0) == 3
    assert after["ilcrc_runs", (("status", "done"),)] >= 1
    assert after["ilcrc_queue_length", ()] == 0 and after["ilcrc_workers_busy", ()] == 0
    assert after["ilcrc_workers", ()] == 1


def test_ready_while_the_database_answers_and_unavailable_once_it_is_gone(service: LiveService):
    """Last in this module: it removes the service's database."""
    ready = httpx.get(f"{service.url}/api/ready", timeout=10)
    assert ready.status_code == 200, ready.text
    assert ready.json()["database"]["ok"] and ready.json()["workers"] == {"ok": True, "workers": 1}
    for suffix in ("", "-wal", "-shm"):
        Path(f"{service.db_path}{suffix}").unlink(missing_ok=True)
    gone = httpx.get(f"{service.url}/api/ready", timeout=10)
    assert gone.status_code == 503, gone.text
    assert gone.json()["status"] == "unavailable"
    assert gone.json()["database"] == {"ok": False, "reason": f"the SQLite file {service.db_path} is gone"}
    assert httpx.get(f"{service.url}/api/health", timeout=10).status_code == 200, "liveness is not readiness"
