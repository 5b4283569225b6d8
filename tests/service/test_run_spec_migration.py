"""Migration 0008 on a database as d81a820's code left it: every run, its metrics, signals and rig replay, a
sweep's links and the queued run all survive the upgrade, on SQLite and PostgreSQL.

The database is made by the service itself (runs, per-trial rows and signal blobs are written the way they
always were), then taken back to revision 0007 (d81a820's head) and given the raw specs that code stored
(it stored the request's spec as sent; this one stores the normalised spec and its format's version). The
upgrade then runs as it would for a lab's database: on the app's start.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from alembic import command
from fastapi.testclient import TestClient
from sqlalchemy import inspect, text

from ilcrc.service.app import create_app
from ilcrc.service.db import alembic_config, make_engine, migration_connection
from ilcrc.service.jobs import JobStarted
from ilcrc.service.settings import Settings
from tests.support.scripted_executor import ScriptedExecutor

pytestmark = pytest.mark.sqlite_file  # runs on both databases by itself

ILC = {"mode": "ilc", "models": 2, "error_path": "current"}
SPECS = [
    {"scheme": ILC, "trials": 3, "samples": 40},
    {"scheme": {"family": "p-type"}, "trials": 3, "samples": 40, "axes": {"x": {}}},
    {"scheme": ILC, "trials": 3, "samples": 40, "axes": {"y": {}}, "rig": {"friction": {}, "random_disturbance": {}}},
]
QUEUED = {"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "trials": 2, "samples": 40}
HEADERS = {"X-Requested-With": "ilcrc"}


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'old.db'}"
    return request.getfixturevalue("postgres").new_database()


def _app(url: str, tmp_path: Path, executor: ScriptedExecutor) -> TestClient:
    values = {"database_url": url, "solutions_dir": tmp_path / "solutions", "viewer_port": None, "workers": 1}
    values |= {"allowed_hosts": ["testserver"]}
    settings = Settings(**{k: v for k, v in values.items() if k in Settings.model_fields})
    return TestClient(create_app(settings, executor=executor), base_url="http://testserver", headers=HEADERS)


def _until_done(client: TestClient, run_id: int, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while (status := client.get(f"/api/runs/{run_id}").json()["status"]) != "done":
        assert time.monotonic() < deadline, f"run {run_id} is {status} after {timeout_s} s"
        time.sleep(0.02)


def _rows(url: str, run_ids: list[int]) -> list[int]:
    """The stored trials of `run_ids`: metric rows, then (trial, axis) signals (`trial_axes` rows before 0012,
    the trials of the `e` series after)."""
    engine = make_engine(url)
    where = f"WHERE run_id IN ({', '.join(map(str, run_ids))})"
    signals = "SELECT sum(trials) FROM axis_series {} AND series = 'e'"
    if not inspect(engine).has_table("axis_series"):
        signals = "SELECT count(*) FROM trial_axes {}"
    with engine.connect() as connection:
        counts = [
            connection.execute(text(q.format(where))).scalar_one() for q in ("SELECT count(*) FROM trials {}", signals)
        ]
    engine.dispose()
    return counts


def _reads(client: TestClient, run_id: int) -> dict:
    """What a user reads of a finished run: the run, its metrics, trial 2's signals and rig replay."""
    run = client.get(f"/api/runs/{run_id}").json()
    out = {"run": {k: run[k] for k in ("name", "status", "scheme", "summary", "progress", "tags")}}
    for path in ("metrics", "trials/2", "rig/2"):
        response = client.get(f"/api/runs/{run_id}/{path}")
        assert response.status_code == 200, (path, response.text)
        out[path] = response.json()
    return out


def _made_by_the_old_code(url: str, tmp_path: Path) -> tuple[list[int], int, dict[int, dict]]:
    """The runs of SPECS done and QUEUED queued, at revision 0007 with the raw specs d81a820 stored."""
    executor = ScriptedExecutor()
    with _app(url, tmp_path, executor) as client:
        ids = [client.post("/api/runs", json={"spec": spec, "tags": ["old"]}).json()["id"] for spec in SPECS]
        for run_id in ids:
            executor.report(JobStarted(run_id))
            executor.finish(run_id)
        queued = client.post("/api/runs", json={"spec": QUEUED}).json()["id"]
        reads = {}
        for run_id in ids:
            _until_done(client, run_id)
            reads[run_id] = _reads(client, run_id)
    engine = make_engine(url)
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.downgrade(cfg, "0007")
    with engine.begin() as connection:
        for run_id, spec in zip([*ids, queued], [*SPECS, QUEUED], strict=True):
            connection.execute(
                text("UPDATE runs SET spec = :spec WHERE id = :id"), {"spec": json.dumps(spec), "id": run_id}
            )
        connection.execute(
            text(
                "INSERT INTO sweeps (id, name, status, created_at, request, points, total, fed)"
                " VALUES (1, 'old sweep', 'done', '2026-12-01', '{}', '[]', 1, 1)"
            )
        )
        connection.execute(
            text("INSERT INTO sweep_runs (sweep_id, position, run_id) VALUES (1, 0, :id)"), {"id": ids[0]}
        )
    engine.dispose()
    return ids, queued, reads


@pytest.fixture
def old_database(database_url: str, tmp_path: Path) -> Iterator[tuple[str, list[int], int, dict[int, dict]]]:
    ids, queued, reads = _made_by_the_old_code(database_url, tmp_path)
    yield database_url, ids, queued, reads | {"rows": _rows(database_url, ids)}


def test_an_old_database_upgrades_with_every_run_intact_and_its_queued_run_runs(old_database, tmp_path):
    url, ids, queued, reads = old_database
    executor = ScriptedExecutor()
    with _app(url, tmp_path, executor) as client:  # the app upgrades to head on start
        listed = client.get("/api/runs", params={"sort": "created_at"}).json()
        assert [r["id"] for r in listed["data"]] == [*ids, queued]
        for run_id, spec in zip(ids, SPECS, strict=True):
            assert _reads(client, run_id) == reads[run_id], run_id
            assert client.get(f"/api/runs/{run_id}").json()["spec"] == spec  # as the old code stored it
        # the queued run, stored raw, is queued again at the start and runs from its stored spec
        assert [run_id for run_id, _ in executor.submitted] == [queued]
        executor.report(JobStarted(queued))
        executor.finish(queued)
        _until_done(client, queued)
        new = client.post("/api/runs", json={"spec": SPECS[0]}).json()["id"]
        assert new > queued  # no id handed out twice (SQLite's rebuild keeps AUTOINCREMENT)
    engine = make_engine(url)
    with engine.connect() as connection:
        versions = dict(connection.execute(text("SELECT id, spec_version FROM runs")).all())
        links = connection.execute(text("SELECT study_id, run_id FROM study_runs")).all()  # sweeps: 0009
    engine.dispose()
    assert versions == {**dict.fromkeys([*ids, queued]), new: 1}  # old rows: raw specs, no version
    assert links == [(1, ids[0])]
    assert _rows(url, ids) == reads["rows"]
