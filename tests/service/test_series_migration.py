"""Migration 0012 (each axis's trials in one blob per series) on a database made by the code of commit 94752fa
(`data/make_94752fa_trials.py` made it, with real runs: three axes, RC with rig effects, a coupled 2x2 plant, a
streamed measured run, a failed run; and recorded what that code's API answered), on SQLite and on PostgreSQL
(the same rows copied into a database at revision 0011): every read of every run answers the same bytes after
the upgrade; a killed upgrade leaves every run as it was or wholly moved and the next one finishes the rest; a
downgrade gives back `trial_axes` row for row; and after the upgrade, a measured run streamed a trial at a time
(a row per trial) reads as the same trials uploaded at once (one row)."""

from __future__ import annotations

import base64
import io
import json
import shutil
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from alembic import command
from alembic.script import ScriptDirectory
from sqlalchemy import Engine, inspect, text

from ilcrc.engine import run as run_spec
from ilcrc.service.db import alembic_config, make_engine, make_sessions, migration_connection
from ilcrc.service.settings import Settings
from ilcrc.service.viewer_source import StoreSource
from tests.service import test_api_logic as in_process
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.sqlite_rows import copy_to_postgres

pytestmark = [pytest.mark.store, pytest.mark.sqlite_file]  # runs on both databases by itself

DATA = Path(__file__).resolve().parent / "data"
OLD_DB = DATA / "94752fa_trials.db"
RECORDED: dict[str, Any] = json.loads((DATA / "94752fa_trials.json").read_text())
ANSWERS: dict[str, Any] = RECORDED["answers"]
TABLES = ("runs", "run_tags", "run_axes", "trials", "trial_axes", "run_analyses")
"""The tables of revision 0011 that hold the old runs, parents first."""
SERIES_PER_AXIS = 7  # y, u, e, mse, mse_channels, effort, peak
GANTRY = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 3, "samples": 40}
"""Old run 1's spec."""


@pytest.fixture(params=["sqlite", "postgresql"])
def old_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    """A database as 94752fa's service left it: a copy of the file, or its rows on PostgreSQL."""
    if request.param == "sqlite":
        shutil.copy(OLD_DB, tmp_path / "ilcrc.db")
        return f"sqlite:///{tmp_path / 'ilcrc.db'}"
    url = request.getfixturevalue("postgres").new_database()
    _migrate(url, "0011")
    copy_to_postgres(OLD_DB, url, TABLES)
    return url


@pytest.fixture
def engine(old_url: str) -> Iterator[Engine]:
    engine = make_engine(old_url)
    yield engine
    engine.dispose()


def _migrate(url: str, revision: str, *, down: bool = False) -> None:
    engine = make_engine(url)
    cfg = alembic_config(Settings().migrations_dir)
    try:
        with engine.connect() as connection, migration_connection(connection):
            cfg.attributes["connection"] = connection
            (command.downgrade if down else command.upgrade)(cfg, revision)
    finally:
        engine.dispose()


def _trial_axes(engine: Engine) -> list[tuple[Any, ...]]:
    """Every `trial_axes` row, blobs as bytes, in key order."""
    with engine.connect() as connection:
        rows = connection.execute(text("SELECT * FROM trial_axes ORDER BY run_id, trial, axis")).all()
    return [tuple(bytes(v) if isinstance(v, memoryview) else v for v in row) for row in rows]


def _series_counts(engine: Engine) -> dict[int, int]:
    with engine.connect() as connection:
        rows = connection.execute(text("SELECT run_id, count(*) FROM axis_series GROUP BY run_id")).all()
    return {run_id: count for run_id, count in rows}


def _revision(engine: Engine) -> str:
    with engine.connect() as connection:
        return str(connection.execute(text("SELECT version_num FROM alembic_version")).scalar_one())


def _assert_every_answer_as_recorded(url: str, tmp_path: Path) -> None:
    """The new service on `url` (its start upgrades it) answers every recorded read with the same bytes."""
    db: Path | str = Path(url.removeprefix("sqlite:///")) if url.startswith("sqlite") else url
    with in_process._client(db, ScriptedExecutor(), solutions_dir=tmp_path / "solutions") as client:
        for path, recorded in ANSWERS.items():
            if path.startswith("/api/"):
                response = client.get(path)
                assert (response.status_code, response.text) == (recorded["status"], recorded["body"]), path
    engine = make_engine(url)
    source = StoreSource(make_sessions(engine).read)
    for key, recorded in ANSWERS.items():
        if key.startswith("viewer "):
            _, run_id, k = key.split()
            assert json.dumps(source.trial(int(run_id), int(k))) == recorded, key
    engine.dispose()


def test_every_read_of_every_old_run_answers_the_same_bytes(old_url, engine, tmp_path):
    _assert_every_answer_as_recorded(old_url, tmp_path)
    assert "trial_axes" not in inspect(engine).get_table_names()
    axes = {1: 3, 2: 1, 3: 1, 4: 3}  # the failed run 5 has none
    assert _series_counts(engine) == {run_id: n * SERIES_PER_AXIS for run_id, n in axes.items()}


def test_a_killed_upgrade_leaves_runs_whole_and_the_next_one_finishes(old_url, engine, tmp_path):
    """Run 3's first blob made unreadable stops the upgrade there, as a kill would: runs 1 and 2 are moved and
    committed, every `trial_axes` row is as the old code left it (so it still reads every run), the revision is
    still 0011; with the blob put back, the next upgrade moves the rest and every read answers as before."""
    before = _trial_axes(engine)
    key = {"run": 3, "trial": 1, "axis": "x"}
    where = "WHERE run_id = :run AND trial = :trial AND axis = :axis"
    with engine.begin() as connection:
        good = connection.execute(text(f"SELECT y FROM trial_axes {where}"), key).scalar_one()
        connection.execute(text(f"UPDATE trial_axes SET y = :bad {where}"), key | {"bad": b"not zlib"})
    with pytest.raises(zlib.error, match="incorrect header check"):
        _migrate(old_url, "head")
    assert _revision(engine) == "0011"
    assert _series_counts(engine) == {1: 3 * SERIES_PER_AXIS, 2: SERIES_PER_AXIS}
    with engine.begin() as connection:
        connection.execute(text(f"UPDATE trial_axes SET y = :good {where}"), key | {"good": good})
    assert _trial_axes(engine) == before
    _assert_every_answer_as_recorded(old_url, tmp_path)
    assert (
        _revision(engine) == ScriptDirectory.from_config(alembic_config(Settings().migrations_dir)).get_current_head()
    )


def test_a_downgrade_gives_back_trial_axes_row_for_row(old_url, engine):
    before = _trial_axes(engine)
    _migrate(old_url, "head")
    _migrate(old_url, "0011", down=True)
    assert _trial_axes(engine) == before
    assert "axis_series" not in inspect(engine).get_table_names()


def test_a_measured_run_streamed_a_trial_at_a_time_reads_as_one_uploaded_at_once(old_url, engine, tmp_path):
    """After the upgrade, the same trials measured against old run 1 streamed one by one (a row per trial and
    series) and uploaded in one file (one row per series) answer every read with the same bytes, the error's
    spectrum across two rows included."""
    result = run_spec(GANTRY)
    db: Path | str = Path(old_url.removeprefix("sqlite:///")) if old_url.startswith("sqlite") else old_url
    with in_process._client(db, ScriptedExecutor(), solutions_dir=tmp_path / "solutions") as client:
        opened = client.post("/api/runs/1/measured", json={"trials": 3, "source": {"tool": "test"}})
        streamed = opened.json()["id"]
        for k in range(3):
            axes = {a: {"y": _b64(x.r - x.e[k]), "u": _b64(x.u[k])} for a, x in result.axes.items()}
            assert client.put(f"/api/runs/{streamed}/measured/trials/{k + 1}", json={"axes": axes}).status_code == 200
        assert client.post(f"/api/runs/{streamed}/measured/finish", json={"ended": "done"}).status_code == 200
        dt = client.get("/api/runs/1/trials/1").json()["dt"]
        fields = {f"y_{a}": (x.r - x.e)[..., 0] for a, x in result.axes.items()}
        fields |= {f"u_{a}": x.u[..., 0] for a, x in result.axes.items()}
        npz = io.BytesIO()
        np.savez(npz, dt=dt, units=np.array(["t=s", "r=m", "u=V", "y=m"]), **fields)
        headers = {"Content-Type": "application/octet-stream"}
        uploaded = client.post("/api/runs/1/measurements", content=npz.getvalue(), headers=headers)
        assert uploaded.status_code == 201, uploaded.text
        for path in ("/metrics", "/trials/1", "/trials/2", "/trials/3", "/spectrum?trials=2", "/export?format=csv"):
            ours, theirs = (client.get(f"/api/runs/{run_id}{path}") for run_id in (streamed, uploaded.json()["id"]))
            assert (ours.status_code, ours.text) == (200, theirs.text), path
    counts = _series_counts(engine)
    assert (counts[streamed], counts[uploaded.json()["id"]]) == (3 * 3 * SERIES_PER_AXIS, 3 * SERIES_PER_AXIS)


def _b64(x: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(x, dtype="<f8").tobytes()).decode()
