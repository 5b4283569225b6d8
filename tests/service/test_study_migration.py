"""Migration 0009 (sweeps and tunings become one `studies` table) on a database made by the code of commit
d81a820 (`data/make_d81a820_studies.py` made it, with real runs, and recorded what that code's API answered),
on SQLite and on PostgreSQL (the same rows copied into a database at revision 0007): every sweep and tuning
answers /api/sweeps and /api/tunings as it did, but for the one intended change (a cancelled sweep's
progress no longer counts the points it never ran); the studies left running go on to their end; a new study
never takes the number, and so the tag, of an old one, deleted ones included; and a downgrade gives back
the old tables row for row."""

from __future__ import annotations

import copy
import json
import shutil
import sqlite3
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from alembic import command
from sqlalchemy import MetaData, create_engine, select

from ilcrc.service.db import alembic_config, make_engine, migration_connection
from ilcrc.service.settings import Settings
from tests.service import test_api_logic as in_process
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.sqlite_rows import copy_to_postgres
from tests.support.studies import finish_study, submit

pytestmark = pytest.mark.sqlite_file  # runs on both databases by itself

DATA = Path(__file__).resolve().parent / "data"
OLD_DB = DATA / "d81a820_studies.db"
ANSWERS: dict[str, Any] = json.loads((DATA / "d81a820_studies.json").read_text())
OLD_TABLES = ("sweeps", "sweep_runs", "tunings", "tuning_evaluations", "tuning_runs")
COPIED = ("runs", "run_tags", "run_axes", "trials", "trial_axes", "run_analyses", *OLD_TABLES)
"""The tables of revision 0007, parents first."""


def _migrate(url: str, revision: str, *, down: bool = False) -> None:
    engine = make_engine(url)
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        (command.downgrade if down else command.upgrade)(cfg, revision)
    engine.dispose()


@pytest.fixture(params=["sqlite", "postgresql"])
def old_database(request: pytest.FixtureRequest, tmp_path: Path) -> Path | str:
    """A database as d81a820's service left it: a copy of the file, or its rows on PostgreSQL."""
    if request.param == "sqlite":
        shutil.copy(OLD_DB, tmp_path / "ilcrc.db")
        return tmp_path / "ilcrc.db"
    url = request.getfixturevalue("postgres").new_database()
    _migrate(url, "0007")
    copy_to_postgres(OLD_DB, url, COPIED)
    return url


@pytest.fixture
def upgraded(old_database: Path | str) -> Iterator[tuple[Any, ScriptedExecutor]]:
    """The new service (one worker, as when the answers were recorded) on the old database, which its start
    upgrades, and its executor, which runs nothing unless the test says so."""
    executor = ScriptedExecutor()
    with in_process._client(old_database, executor, workers=1) as client:
        yield client, executor


def _expected(path: str) -> Any:
    """What d81a820 answered at `path`, with the one intended change: a cancelled sweep counts as done only
    the points it ran (their runs all created and ended), not the points it never fed."""
    answer = copy.deepcopy(ANSWERS[path])
    sweeps = answer.get("data", [answer])
    for sweep in sweeps if path.startswith("/api/sweeps") else []:
        if sweep["status"] == "cancelled":
            points = ANSWERS[f"/api/sweeps/{sweep['id']}"]["points"]
            sweep["progress"]["done"] = sum(all(r["run_id"] is not None for r in p["runs"]) for p in points)
    return answer


def test_every_old_sweep_and_tuning_answers_as_it_did(upgraded):
    client, _executor = upgraded
    cancelled = ANSWERS["/api/sweeps/3"]
    assert cancelled["status"] == "cancelled" and cancelled["progress"]["done"] == 40  # the old count, all 40
    assert _expected("/api/sweeps/3")["progress"]["done"] < 40
    for path in ANSWERS:
        params = {"limit": 100} if path.count("/") == 2 else {}
        response = client.get(path, params=params)
        assert response.status_code == 200, (path, response.text)
        assert response.json() == _expected(path), path


def test_the_studies_left_running_go_on_to_their_end(upgraded):
    client, executor = upgraded
    sweep = finish_study(client, executor, "/api/sweeps/5")
    assert sweep["status"] == "done" and sweep["progress"] == {"done": 3, "total": 3, "runs": 3}
    assert [p["status"] for p in sweep["points"]] == ["done"] * 3
    assert [p["params"] for p in sweep["points"]] == [p["params"] for p in ANSWERS["/api/sweeps/5"]["points"]]
    tuning = finish_study(client, executor, "/api/tunings/4")
    assert tuning["status"] == "done" and tuning["progress"] == {"done": 3, "total": 3}
    assert [e["state"] for e in tuning["evaluations"]] == ["complete"] * 3
    assert tuning["evaluations"][0]["params"] == ANSWERS["/api/tunings/4"]["evaluations"][0]["params"]
    assert len({str(e["params"]) for e in tuning["evaluations"]}) == 3


def test_a_new_study_never_takes_an_old_ones_number(upgraded):
    client, executor = upgraded
    body = {"spec": {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}}
    sweep = submit(client, "/api/sweeps", {**body, "grid": {"weights.q1": [1.0]}})
    tuning = submit(client, "/api/tunings", {**body, "space": {"weights.q1": [1.0, 2.0]}, "evaluations": 1})
    assert sweep["id"] > 5 and tuning["id"] > 4  # sweep 4 and tuning 3 were deleted: theirs are not reused
    assert client.get("/api/sweeps").json()["count"] == 5 and client.get("/api/tunings").json()["count"] == 4
    finish_study(client, executor, f"/api/sweeps/{sweep['id']}")
    assert client.get("/api/runs", params={"tag": f"sweep-{sweep['id']}"}).json()["count"] == 1


def _rows(url: str) -> dict[str, set[str]]:
    """Every row of the old studies' tables, as sorted JSON (so that both databases' values compare)."""
    engine = create_engine(url)
    tables = MetaData()
    tables.reflect(engine, only=OLD_TABLES)
    with engine.connect() as connection:
        out = {
            name: {
                json.dumps(dict(row._mapping), sort_keys=True, default=str) for row in connection.execute(select(table))
            }
            for name, table in tables.tables.items()
        }
    engine.dispose()
    return out


def test_a_downgrade_gives_back_the_old_tables_row_for_row(old_database):
    url = old_database if isinstance(old_database, str) else f"sqlite:///{old_database}"
    before = _rows(url)
    _migrate(url, "head")
    _migrate(url, "0007", down=True)
    assert _rows(url) == before
    if isinstance(old_database, Path):
        with sqlite3.connect(old_database) as db:
            seen = dict(db.execute("SELECT name, seq FROM sqlite_sequence").fetchall())
        assert seen["sweeps"] >= 5 and seen["tunings"] >= 4  # ids once handed out are still not reused
