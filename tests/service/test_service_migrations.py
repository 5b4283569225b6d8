"""Alembic: upgrade an empty file to head, down to base and up again; the models match the migrations."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import inspect

from ilcrc.service.db import alembic_config, make_engine, upgrade_to_head
from ilcrc.service.models import Base
from ilcrc.service.settings import Settings

REPO = Path(__file__).resolve().parents[2]
TABLES = {"runs", "run_tags", "run_axes", "trials", "trial_axes"}


def _tables(engine) -> set[str]:
    return set(inspect(engine).get_table_names()) - {"alembic_version"}


def test_upgrade_downgrade_upgrade_and_models_match(tmp_path):
    engine = make_engine(f"sqlite:///{tmp_path / 'm.db'}")
    migrations = Settings().migrations_dir
    upgrade_to_head(engine, migrations)
    assert _tables(engine) == TABLES
    cfg = alembic_config(migrations)
    with engine.begin() as connection:
        cfg.attributes["connection"] = connection
        command.downgrade(cfg, "base")
    assert _tables(engine) == set()
    upgrade_to_head(engine, migrations)
    with engine.connect() as connection:
        context = MigrationContext.configure(connection)
        assert context.get_current_revision() == ScriptDirectory.from_config(cfg).get_current_head()
        assert compare_metadata(context, Base.metadata) == []
    with engine.connect() as connection:
        assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
    engine.dispose()


def test_alembic_command_line_from_the_repo_root(tmp_path):
    env = {**os.environ, "ILCRC_DATABASE_URL": f"sqlite:///{tmp_path / 'cli.db'}"}
    alembic = [sys.executable, "-m", "alembic"]
    for args in (["upgrade", "head"], ["downgrade", "base"], ["upgrade", "head"]):
        done = subprocess.run([*alembic, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
    current = subprocess.run([*alembic, "current"], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert "(head)" in current.stdout
