"""The API's logic in process: `TestClient(create_app(...))` on a real SQLite file and a real PostgreSQL
database, with a scripted executor standing in for the worker processes, so that event orders a real
pool produces only by chance (a result while the database is locked, progress after a cancel) are
produced on purpose."""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from ilcrc.client import parse_sse
from ilcrc.engine.baselines import register, unregister
from ilcrc.service.app import create_app
from ilcrc.service.jobs import JobProgress, JobStarted
from ilcrc.service.settings import Settings
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.studies import until
from tests.support.toy_family import TOY

pytestmark = [pytest.mark.store, pytest.mark.sqlite_file]  # runs on both databases by itself

SPEC = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}
HEADERS = {"X-Requested-With": "ilcrc"}


@pytest.fixture
def executor() -> ScriptedExecutor:
    return ScriptedExecutor()


def _client(db: Path | str, executor: ScriptedExecutor, **settings: object) -> TestClient:
    """A client of a new app on the SQLite file `db` or the database URL `db`."""
    values = {"viewer_port": None, "workers": 1, "allowed_hosts": ["testserver"]} | settings
    if isinstance(db, Path):
        values["database_url"] = f"sqlite:///{db}"
        values["solutions_dir"] = db.parent / "solutions"
    else:
        values["database_url"] = db
    app = create_app(Settings(**_known(values)), executor=executor)
    return TestClient(app, base_url="http://testserver", headers=HEADERS)


def _known(values: dict[str, object]) -> dict[str, object]:
    """Settings this version knows (the host allow-list may not exist on every branch of the API)."""
    return {k: v for k, v in values.items() if k in Settings.model_fields}


@pytest.fixture(params=["sqlite", "postgresql"])
def client(request: pytest.FixtureRequest, tmp_path: Path, executor: ScriptedExecutor) -> Iterator[TestClient]:
    """A client on a fresh SQLite file, and on a fresh database of the session's PostgreSQL server."""
    db = tmp_path / "api.db" if request.param == "sqlite" else request.getfixturevalue("postgres").new_database()
    with _client(db, executor, solutions_dir=tmp_path / "solutions") as c:
        yield c


def _submit(client: TestClient, spec: dict = SPEC) -> int:
    response = client.post("/api/runs", json={"spec": spec})
    assert response.status_code == 202, response.text
    return response.json()["id"]


def _wait_status(client: TestClient, run_id: int, status: str, timeout_s: float = 60.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        run = client.get(f"/api/runs/{run_id}").json()
        if run["status"] == status:
            return run
        time.sleep(0.02)
    raise AssertionError(f"run {run_id} is {run['status']}, not {status}, after {timeout_s} s")


def test_a_run_goes_queued_running_done_with_live_progress(client, executor):
    run_id = _submit(client)
    assert executor.submitted == [(run_id, SPEC)]
    assert client.get(f"/api/runs/{run_id}").json()["status"] == "queued"
    executor.report(JobStarted(run_id))
    _wait_status(client, run_id, "running")
    executor.report(JobProgress(run_id, 2, 3, 1e-3))
    assert client.get(f"/api/runs/{run_id}").json()["progress"] == {"trial": 2, "trials": 3}
    executor.finish(run_id)
    run = _wait_status(client, run_id, "done")
    assert run["progress"] == {"trial": 3, "trials": 3} and run["summary"]["final_mse"] > 0
    assert len(client.get(f"/api/runs/{run_id}/metrics").json()["mse"]) == 3
    events = list(parse_sse(client.get(f"/api/runs/{run_id}/events").iter_lines()))
    assert [kind for kind, _ in events] == ["done"]


def test_reads_of_a_run_before_it_is_done_are_not_kept_and_a_deleted_run_is_gone(client, executor):
    """Finished runs' bodies are encoded once (service/finished_reads.py): what was read while the run was
    running must not be served after it is done, nor anything after the run is deleted."""
    run_id = _submit(client)
    executor.report(JobStarted(run_id))
    _wait_status(client, run_id, "running")
    assert client.get(f"/api/runs/{run_id}/metrics").json()["mse"] == []
    assert client.get(f"/api/runs/{run_id}/trials/1").status_code == 404
    executor.finish(run_id)
    _wait_status(client, run_id, "done")
    first = client.get(f"/api/runs/{run_id}/metrics")
    assert len(first.json()["mse"]) == 3
    assert client.get(f"/api/runs/{run_id}/metrics").content == first.content
    trial = client.get(f"/api/runs/{run_id}/trials/3")
    assert trial.status_code == 200 and trial.json()["trial"] == 3
    assert client.delete(f"/api/runs/{run_id}").status_code == 204
    assert client.get(f"/api/runs/{run_id}/metrics").status_code == 404
    assert client.get(f"/api/runs/{run_id}/trials/3").status_code == 404


def test_progress_reported_after_a_cancel_is_ignored(client, executor):
    run_id = _submit(client)
    executor.report(JobStarted(run_id))
    _wait_status(client, run_id, "running")
    assert client.post(f"/api/runs/{run_id}/cancel").status_code == 200
    assert executor.cancelled == [run_id]
    executor.report(JobProgress(run_id, 1, 3, 1e-3))  # the worker had not seen the stop yet
    assert client.app.state.jobs.hub.progress(run_id) is None
    assert client.get(f"/api/runs/{run_id}").json()["status"] == "cancelled"


def test_a_deleted_newest_id_is_not_handed_out_again(client, executor):
    first = _submit(client)
    executor.report(JobStarted(first))
    executor.report(JobProgress(first, 2, 3, 1e-3))
    assert client.delete(f"/api/runs/{first}").status_code == 204
    second = _submit(client)
    assert second > first
    assert client.get(f"/api/runs/{second}").json()["progress"] == {"trial": 0, "trials": 3}


def test_a_registered_family_is_offered_run_and_stored_and_refused_once_unregistered(client, executor):
    """The toy family (one module, one `register` line) end to end: /api/schemes offers it, a run of it is
    stored with its family's name (longer than the 16 characters runs.family held before migration 0008,
    enforced on PostgreSQL) and runs to its result; unregistered, a spec naming it is 422."""
    register(TOY)
    try:
        families = {f["family"]: f for f in client.get("/api/schemes").json()["families"]}
        assert families[TOY.name]["parameters"]["gamma"]["default"] == 20.0
        spec = {"scheme": {"family": TOY.name}, "trials": 3, "samples": 40, "axes": {"x": {}}}
        run_id = _submit(client, spec)
        executor.report(JobStarted(run_id))
        executor.finish(run_id)
        run = _wait_status(client, run_id, "done")
        assert run["scheme"] == {"family": TOY.name, "mode": "ilc"}  # the mode from its record
        assert run["spec"] == spec and run["summary"]["final_mse"] > 0
        assert [r["id"] for r in client.get("/api/runs").json()["data"]] == [run_id]
    finally:
        unregister(TOY.name)
    refused = client.post("/api/runs", json={"spec": spec})
    assert refused.status_code == 422 and refused.json()["detail"][0]["loc"][:3] == ["body", "spec", "scheme"]


def test_a_result_that_meets_a_locked_database_is_stored_once_it_is_free(tmp_path, executor):
    with _client(tmp_path / "locked.db", executor, busy_timeout_ms=500) as client:  # the 503 comes after 0.5 s
        run_id = _submit(client)
        executor.report(JobStarted(run_id))
        _wait_status(client, run_id, "running")
        lock = sqlite3.connect(tmp_path / "locked.db", isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")
        executor.finish(run_id)
        assert client.get(f"/api/runs/{run_id}").json()["status"] == "running"  # WAL readers still read
        busy = client.post("/api/runs", json={"spec": SPEC})
        assert busy.status_code == 503 and "database" in busy.json()["detail"]
        lock.execute("ROLLBACK")
        lock.close()
        assert _wait_status(client, run_id, "done")["summary"] is not None


def test_a_result_the_database_refuses_too_long_fails_the_run_with_the_reason(tmp_path, executor, caplog):
    with _client(tmp_path / "stuck.db", executor, store_patience_s=0.5, busy_timeout_ms=500) as client:
        run_id = _submit(client)
        executor.report(JobStarted(run_id))
        _wait_status(client, run_id, "running")
        lock = sqlite3.connect(tmp_path / "stuck.db", isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")
        executor.finish(run_id)
        # the result's writes give up once patience is out (the writer says so), the run's failure then waits
        until(lambda: "its result could not be stored" in caplog.text, timeout_s=60)
        lock.execute("ROLLBACK")
        lock.close()
        run = _wait_status(client, run_id, "failed")
        assert "could not be stored in the database" in run["error"] and "locked" in run["error"]


def test_a_start_the_database_refuses_holds_up_no_result_behind_it_and_is_stored_with_the_end(
    tmp_path, executor, caplog
):
    """One writer stores every job event in turn: a start that waited for the store without end would keep
    the results queued behind it from their patience (and from failing, saying why, while the store is away)."""
    with _client(tmp_path / "stuck.db", executor, store_patience_s=0.5, busy_timeout_ms=500) as client:
        first, second = _submit(client), _submit(client)
        executor.report(JobStarted(first))
        _wait_status(client, first, "running")
        lock = sqlite3.connect(tmp_path / "stuck.db", isolation_level=None)
        lock.execute("BEGIN EXCLUSIVE")
        executor.report(JobStarted(second))
        executor.finish(first)
        until(lambda: "its result could not be stored" in caplog.text, timeout_s=30)
        assert f"run {second}: its start could not be stored" in caplog.text
        lock.execute("ROLLBACK")
        lock.close()
        assert "could not be stored in the database" in _wait_status(client, first, "failed")["error"]
        assert client.get(f"/api/runs/{second}").json()["status"] == "queued"  # its start goes with its end
        executor.finish(second)
        run = _wait_status(client, second, "done")
        assert run["summary"]["final_mse"] > 0 and run["started_at"] is not None
        assert run["started_at"] <= run["finished_at"]


@pytest.mark.parametrize(
    "path",
    [
        "/api/runs/9223372036854775808",
        "/api/runs/1000000000000000000000000000000",
        "/api/runs/2147483648",
        "/api/runs/1/trials/9223372036854775808",
    ],
)
def test_ids_past_the_database_range_are_422(client, path):
    response = client.get(path)
    assert response.status_code == 422 and response.json()["detail"][0]["loc"][0] == "path"


def test_an_offset_past_the_database_range_is_422(client):
    response = client.get("/api/runs", params={"offset": 2**63})
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["query", "offset"]


def _strict(text: str) -> dict:
    """The answer's JSON, failing the test on NaN or Infinity (which strict JSON does not have)."""
    return json.loads(text, parse_constant=lambda name: pytest.fail(f"{name} in the answer"))


@pytest.mark.parametrize(
    "body",
    [
        '{"spec": {}, "name": NaN}',
        '{"spec": {}, "notes": "x", "tags": [Infinity]}',
        '{"spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "weights": {"q1": -Infinity}}}',
    ],
)
def test_nan_and_infinity_anywhere_are_422_in_strict_json(client, body):
    response = client.post("/api/runs", content=body, headers={"Content-Type": "application/json"})
    assert response.status_code == 422
    _strict(response.text)


def test_a_mode_that_never_decays_is_null_in_a_runs_analysis_as_in_a_design_and_is_stored(client):
    # Section 3.2's estimator keeps the internal model's mode at z = 1: computed |z| = 1 + 7e-16 here, which
    # never decays (decay_samples inf); JSON has no infinity, and this GET answered 500 for it
    spec = {"scheme": {"mode": "ilc", "models": 1, "error_path": "previous"}, "axes": {"x": {}}}
    run_id = _submit(client, spec)
    design = client.post("/api/designs", json={"spec": spec})
    assert design.status_code == 200, design.text
    first, again = (client.get(f"/api/runs/{run_id}/analysis") for _ in range(2))  # computed, then read back
    assert first.status_code == again.status_code == 200, first.text
    analysis = _strict(first.text)
    assert analysis == _strict(again.text) == _strict(design.text)
    modes = analysis["axes"]["x"]["slowest_modes"]
    assert all(mode["decay_samples"] is None for mode in modes if mode["abs"] >= 1)
    assert all(mode["decay_samples"] > 0 for mode in modes if mode["abs"] < 1)


def test_nan_in_clone_overrides_is_422(client, executor):
    run_id = _submit(client)
    response = client.post(
        f"/api/runs/{run_id}/clone",
        content='{"overrides": {"trials": NaN}}',
        headers={"Content-Type": "application/json"},
    )
    assert response.status_code == 422


def test_a_chunked_body_over_the_limit_is_413(client):
    def chunks() -> Iterator[bytes]:
        yield b'{"spec": {}, "notes": "'
        for _ in range(1100):
            yield b"x" * 1024
        yield b'"}'

    response = client.post("/api/runs", content=chunks(), headers={"Content-Type": "application/json"})
    assert response.status_code == 413 and "larger than" in response.json()["detail"]


@pytest.mark.parametrize(
    ("method", "path", "body"),
    [
        ("GET", "/api/runs?tag=a%00b", None),
        ("POST", "/api/runs", {"spec": {}, "name": "a\x00b"}),
        ("POST", "/api/runs", {"spec": {}, "tags": ["t\x00"]}),
    ],
)
def test_a_nul_character_is_422_not_a_database_error(client, method, path, body):
    """PostgreSQL cannot store a NUL in text; the API refuses one before the database sees it."""
    response = client.request(method, path, json=body)
    assert response.status_code == 422 and "NUL" in response.json()["detail"][0]["msg"]
