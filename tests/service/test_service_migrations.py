"""Alembic: upgrade an empty database to head, down to base and up again, on SQLite and PostgreSQL; the
models match the migrations; an upgrade keeps every stored row."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import MetaData, inspect
from sqlalchemy.orm import Session

from ilcrc.service import repository as repo
from ilcrc.service.db import alembic_config, make_engine, migration_connection, upgrade_to_head
from ilcrc.service.models import Base
from ilcrc.service.settings import Settings

# runs on both databases by itself
# slow, left out of --quick: Alembic's CLI and live services
pytestmark = [pytest.mark.store, pytest.mark.sqlite_file, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
TABLES = {"runs", "run_tags", "run_axes", "trials", "axis_series", "run_analyses", "studies", "study_points"}
TABLES |= {"study_runs"}


def _tables(engine) -> set[str]:
    return set(inspect(engine).get_table_names()) - {"alembic_version"}


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'm.db'}"
    return request.getfixturevalue("postgres").new_database()


def test_upgrade_downgrade_upgrade_and_models_match(database_url):
    engine = make_engine(database_url)
    migrations = Settings().migrations_dir
    upgrade_to_head(engine, migrations)
    assert _tables(engine) == TABLES
    cfg = alembic_config(migrations)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.downgrade(cfg, "base")
    assert _tables(engine) == set()
    upgrade_to_head(engine, migrations)
    with engine.connect() as connection:
        context = MigrationContext.configure(connection)
        assert context.get_current_revision() == ScriptDirectory.from_config(cfg).get_current_head()
        assert compare_metadata(context, Base.metadata) == []
    if engine.dialect.name == "sqlite":
        with engine.connect() as connection:
            assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
    engine.dispose()


def test_the_autoincrement_upgrade_keeps_every_row_and_never_reuses_an_id(tmp_path):
    db = tmp_path / "old.db"
    engine = make_engine(f"sqlite:///{db}")
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, "0001")  # a database as the first release left it, with three runs
    with sqlite3.connect(db) as old:
        for run_id in (1, 2, 3):
            old.execute(
                "INSERT INTO runs (id, name, notes, status, created_at, mode, models, error_path, spec, trials,"
                " trials_done, engine_version) VALUES (?, ?, '', 'done', '2026-12-01', 'ilc', 2, 'current', '{}',"
                " 1, 1, '0.1.0')",
                (run_id, f"run {run_id}"),
            )
            old.execute("INSERT INTO run_tags VALUES (?, 'paper', 0)", (run_id,))
            old.execute("INSERT INTO trials VALUES (?, 1, 1e-3, 1e-2, 1e-1)", (run_id,))
    upgrade_to_head(engine, Settings().migrations_dir)
    engine.dispose()
    with sqlite3.connect(db) as new:
        counts = [
            new.execute(f"SELECT count(*) FROM {table}").fetchone()[0] for table in ("runs", "run_tags", "trials")
        ]
        assert counts == [3, 3, 3]
        new.execute("PRAGMA foreign_keys=ON")
        new.execute("DELETE FROM runs WHERE id = 3")
        new.execute(
            "INSERT INTO runs (name, notes, status, created_at, mode, models, error_path, spec, trials,"
            " trials_done, engine_version) VALUES ('next', '', 'queued', '2026-12-02', 'ilc', 2, 'current',"
            " '{}', 1, 0, '0.1.0')"
        )
        assert [row[0] for row in new.execute("SELECT id FROM runs ORDER BY id")] == [1, 2, 4]
        assert new.execute("SELECT count(*) FROM trials").fetchone()[0] == 2  # run 3's trial went with it


def test_alembic_command_line_from_the_repo_root(tmp_path):
    env = {**os.environ, "ILCRC_DATABASE_URL": f"sqlite:///{tmp_path / 'cli.db'}"}
    alembic = [sys.executable, "-m", "alembic"]
    for args in (["upgrade", "head"], ["downgrade", "base"], ["upgrade", "head"]):
        done = subprocess.run([*alembic, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
    current = subprocess.run([*alembic, "current"], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert "(head)" in current.stdout


def test_the_list_columns_upgrade_labels_and_indexes_every_stored_run(database_url):
    """0010 (after 0008 and 0009) on a database 0007 left with runs: every run keeps its rows, gets its
    condition from its spec and its search text from its name, tags and notes, and the list finds it by them."""
    engine = make_engine(database_url)
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, "0007")
    old = MetaData()
    old.reflect(engine, only=["runs", "run_tags"])
    runs, tags = old.tables["runs"], old.tables["run_tags"]
    specs = {
        1: {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}},
        2: {"rig": {"friction": {}, "saturation": {"limit": 8.0}, "seed": 2}, "true_plant": {"gain": 1.3}},
        3: {"axes": {"x": {"noise": {"std": 1e-5, "seed": 1}}}},
    }
    with engine.begin() as connection:
        for run_id, spec in specs.items():
            connection.execute(
                runs.insert().values(
                    id=run_id,
                    name=f"Run {run_id}",
                    notes="slow at 17 Hz" if run_id == 3 else "",
                    status="done",
                    created_at=datetime(2026, 12, 1),
                    family="internal-model",
                    mode="ilc",
                    models=2,
                    error_path="current",
                    spec=spec,
                    trials=1,
                    trials_done=1,
                    engine_version="0.1.0",
                )
            )
            connection.execute(tags.insert().values(run_id=run_id, tag="Paper" if run_id == 1 else "lab", position=0))
    upgrade_to_head(engine, Settings().migrations_dir)
    with Session(engine) as session:
        labels = {run.id: run.condition for run in repo.list_runs(session, limit=10)[0]}
        assert labels == {1: "design model", 2: "friction + saturation (limit 8), gain 1.3", 3: "X: noise 10 µm"}
        found = lambda q: [run.id for run in repo.list_runs(session, filters=repo.RunFilter(q=q))[0]]  # noqa: E731
        assert found("paper") == [1] and found("lab") == [3, 2] and found("17 hz") == [3] and found("run 2") == [2]
        assert [r.tags for r in repo.list_runs(session, filters=repo.RunFilter(ids=[1]))[0]] == [["Paper"]]
    index_names = {ix["name"] for ix in inspect(engine).get_indexes("run_tags")}
    assert "ix_run_tags_tag_run_id" in index_names and "ix_run_tags_tag" not in index_names
    engine.dispose()


def test_measured_runs_upgrade_keeps_every_run_and_its_id_sequence(database_url):
    """0011 on a database as 0010 left it (three runs, the newest deleted): every run readable as a simulated run
    with its list columns and indexes, and the deleted id still never handed out again (SQLite rebuilds the table
    for the foreign key)."""
    engine = make_engine(database_url)
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, "0010")
    insert = (
        "INSERT INTO runs (name, notes, status, created_at, mode, models, error_path, spec, trials, trials_done,"
        " engine_version, family) VALUES ('old', '', 'done', '2026-12-01', 'ilc', 2, 'current', '{}', 1, 1, '0.1.0',"
        " 'internal-model')"
    )
    with engine.begin() as db:
        for _ in range(3):
            db.exec_driver_sql(insert)
        db.exec_driver_sql("INSERT INTO trials VALUES (1, 1, 1e-3, 1e-2, 1e-1)")
        db.exec_driver_sql("DELETE FROM runs WHERE id = 3")
    upgrade_to_head(engine, Settings().migrations_dir)
    with engine.begin() as db:
        rows = db.exec_driver_sql("SELECT id, kind, design_run_id, measurement, condition FROM runs ORDER BY id").all()
        simulated = ("simulated", None, None, "design model")
        assert [tuple(row) for row in rows] == [(1, *simulated), (2, *simulated)]
        assert db.exec_driver_sql("SELECT count(*) FROM trials").scalar() == 1
        db.exec_driver_sql(insert)
        assert db.exec_driver_sql("SELECT max(id) FROM runs").scalar() == 4
    kept = {ix["name"] for ix in inspect(engine).get_indexes("runs")}  # 0010's, through SQLite's rebuild
    assert {"ix_runs_condition", "ix_runs_scheme", "ix_runs_kind"} <= kept, kept
    engine.dispose()


def test_the_origin_upgrade_tells_each_stored_run_which_study_made_it(database_url):
    """0013 on a database as 0012 left it (a sweep's run, a tuning's run, a run of its own): each run's origin
    from the study that links it, the origin filter finds each, and a downgrade drops the column and its index."""
    engine = make_engine(database_url)
    cfg = alembic_config(Settings().migrations_dir)

    def to(revision: str, *, down: bool = False) -> None:
        with engine.connect() as connection, migration_connection(connection):
            cfg.attributes["connection"] = connection
            (command.downgrade if down else command.upgrade)(cfg, revision)

    to("0012")
    run = (
        "INSERT INTO runs (name, notes, status, created_at, mode, models, error_path, spec, trials, trials_done,"
        " engine_version, family, kind) VALUES ('{0}', '', 'done', '2026-12-0{1}', 'ilc', 2, 'current', '{{}}', 1, 1,"
        " '0.1.0', 'internal-model', 'simulated')"
    )
    study = (
        "INSERT INTO studies (id, kind, number, sampler, name, status, created_at, request, total, fed)"
        " VALUES ({0}, '{1}', {0}, 'grid', '', 'done', '2026-12-01', '{{}}', 1, 1)"
    )
    with engine.begin() as db:
        for day, name in enumerate(("swept", "tuned", "alone"), start=1):
            db.exec_driver_sql(run.format(name, day))
        for study_id, kind in ((1, "sweep"), (2, "tuning")):
            db.exec_driver_sql(study.format(study_id, kind))
            db.exec_driver_sql(
                f"INSERT INTO study_runs (study_id, point, condition, run_id) VALUES ({study_id}, 0, 0, {study_id})"
            )
    to("0013")
    with engine.begin() as db:
        rows = db.exec_driver_sql("SELECT name, origin FROM runs ORDER BY id").all()
    assert [tuple(row) for row in rows] == [("swept", "sweep"), ("tuned", "tuning"), ("alone", "single")]
    with Session(engine) as session:
        found = {
            origin: [run.name for run in repo.list_runs(session, filters=repo.RunFilter(origin=origin))[0]]
            for origin in ("single", "sweep", "tuning", "study")
        }
    assert found == {"single": ["alone"], "sweep": ["swept"], "tuning": ["tuned"], "study": ["tuned", "swept"]}
    assert "ix_runs_origin" in {ix["name"] for ix in inspect(engine).get_indexes("runs")}
    to("0012", down=True)
    assert "origin" not in {column["name"] for column in inspect(engine).get_columns("runs")}
    engine.dispose()
