"""Upgrades as a lab runs them: `ilcrc db current | check | upgrade` on a database the previous version made
(each step logged), and a database a newer ilcrc migrated, which `ilcrc serve` refuses with one line naming
both revisions and what to do (exit status 2, so that a container restarted on failure stops trying)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from alembic import command
from alembic.script import ScriptDirectory

from ilcrc.service.db import alembic_config, make_engine, migration_connection, upgrade_to_head
from ilcrc.service.settings import Settings
from tests.support.live_server import free_port, serve_command, service_env

# runs on both databases by itself
# slow, left out of --quick: live services on old and newer databases
pytestmark = [pytest.mark.sqlite_file, pytest.mark.slow]

FUTURE = "9999_from_a_newer_ilcrc"


def _head_and_previous() -> tuple[str, str]:
    script = ScriptDirectory.from_config(alembic_config(Settings().migrations_dir))
    head = script.get_revision(script.get_current_head())
    return head.revision, str(head.down_revision)


def _migrate(url: str, revision: str) -> None:
    engine = make_engine(url)
    cfg = alembic_config(Settings().migrations_dir)
    with engine.connect() as connection, migration_connection(connection):
        cfg.attributes["connection"] = connection
        command.upgrade(cfg, revision)
    engine.dispose()


def _db(url: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = service_env({"ILCRC_DATABASE_URL": url})
    return subprocess.run(
        [sys.executable, "-m", "ilcrc", "db", *args], capture_output=True, text=True, env=env, timeout=120
    )


@pytest.fixture(params=["sqlite", "postgresql"])
def database_url(request: pytest.FixtureRequest, tmp_path: Path) -> str:
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'lab.db'}"
    return request.getfixturevalue("postgres").new_database()


def test_db_check_and_upgrade_take_a_previous_versions_database_to_this_ones(database_url: str):
    head, previous = _head_and_previous()
    _migrate(database_url, previous)
    behind = _db(database_url, "check")
    assert behind.returncode == 1 and f": {previous}; this ilcrc's newest revision is {head} (behind)" in behind.stdout
    upgraded = _db(database_url, "upgrade")
    assert upgraded.returncode == 0, upgraded.stderr
    steps = [line for line in upgraded.stderr.splitlines() if "Running upgrade" in line]
    assert len(steps) == 1 and f"INFO alembic.runtime.migration [-] Running upgrade {previous} -> {head}," in steps[0]
    assert "now: database " in upgraded.stdout and f": {head}; this ilcrc's newest revision is {head} (current)" in (
        upgraded.stdout
    )
    current = _db(database_url, "check")
    assert current.returncode == 0 and current.stdout.strip().endswith("(current)"), current.stdout
    assert _db(database_url, "current").returncode == 0


def test_a_database_a_newer_ilcrc_migrated_is_refused_in_one_line_and_left_alone(database_url: str, tmp_path: Path):
    head, _ = _head_and_previous()
    engine = make_engine(database_url)
    upgrade_to_head(engine, Settings().migrations_dir)
    with engine.begin() as connection:
        connection.exec_driver_sql(f"UPDATE alembic_version SET version_num = '{FUTURE}'")
    engine.dispose()

    cmd = serve_command(port=free_port(), viewer_port=free_port(), db_path=None, workers=1)
    served = subprocess.run(
        cmd, capture_output=True, text=True, timeout=120, env=service_env({"ILCRC_DATABASE_URL": database_url})
    )
    assert served.returncode == 2, served.stderr
    lines = served.stderr.strip().splitlines()
    assert len(lines) == 1, served.stderr
    assert lines[0].startswith("ilcrc serve: the database ") and f"at schema revision {FUTURE}, newer than " in lines[0]
    assert f"this ilcrc's newest, {head}" in lines[0] and "Run that version" in lines[0] and "backup" in lines[0]
    assert served.stdout == "", "nothing started"

    check = _db(database_url, "check")
    assert check.returncode == 2 and check.stdout.strip().endswith("(newer)"), check.stdout
    refused = _db(database_url, "upgrade")
    assert refused.returncode == 2 and refused.stderr.startswith("ilcrc db: the database "), refused.stderr
    engine = make_engine(database_url)
    with engine.connect() as connection:
        assert connection.exec_driver_sql("SELECT version_num FROM alembic_version").scalar() == FUTURE
    engine.dispose()


def test_db_current_of_a_missing_file_says_so_and_creates_nothing(tmp_path: Path):
    missing = tmp_path / "nowhere" / "ilcrc.db"
    done = _db(f"sqlite:///{missing}", "current")
    assert done.returncode == 1 and done.stderr.strip() == f"ilcrc db: there is no database at {missing}"
    assert not missing.parent.exists()


def test_reading_the_revisions_imports_no_engine():
    """`ilcrc db current` and `db check` load every revision script to find the head: none may import the engine
    (2 s of CPU and 130 MB that a revision labelling stored runs needs only when it has some)."""
    probe = (
        "import sys\n"
        "from alembic.script import ScriptDirectory\n"
        "from ilcrc.service.db import alembic_config\n"
        "from ilcrc.service.settings import Settings\n"
        "ScriptDirectory.from_config(alembic_config(Settings().migrations_dir)).get_current_head()\n"
        "print(sorted(name for name in sys.modules if name.startswith('ilcrc.engine')))\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=service_env(), timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
