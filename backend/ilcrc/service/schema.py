"""The database's schema against this code's migrations (Alembic): the revision a database is at, the newest
this code knows (its head), and the upgrade, which refuses a database a newer ilcrc has migrated past it.

A database is *empty* (no revision yet), *behind* (an older revision of this code: `upgrade` migrates it),
*current* (at the head), or *newer* (a revision this code does not know: a newer ilcrc wrote it, and this one
must not touch it; `NewerSchema` says so in one line). Alembic logs each step of an upgrade at INFO
(`Running upgrade 0006 -> 0007, ...`) under `alembic.runtime.migration`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from pathlib import Path

from alembic.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine

from .db import alembic_config, upgrade_to_head

__all__ = ["NewerSchema", "SchemaState", "Standing", "state", "upgrade"]


class Standing(enum.StrEnum):
    empty = "empty"
    behind = "behind"
    current = "current"
    newer = "newer"


@dataclass(frozen=True)
class SchemaState:
    """Where a database's schema stands: its revision (None when empty) and this code's head."""

    where: str  # the database, as printed (the password hidden)
    revision: str | None
    head: str
    standing: Standing

    def line(self) -> str:
        """One line for `ilcrc db current` and the log."""
        at = self.revision or "no revision (empty)"
        return f"database {self.where}: {at}; this ilcrc's newest revision is {self.head} ({self.standing})"


class NewerSchema(RuntimeError):
    """The database's revision is newer than this code knows; the message says what to do."""

    def __init__(self, schema: SchemaState) -> None:
        super().__init__(
            f"the database {schema.where} is at schema revision {schema.revision}, newer than this ilcrc's "
            f"newest, {schema.head}: a newer ilcrc has migrated it. Run that version (or newer), or restore a "
            f"backup taken before the upgrade (README, 'Upgrade'); this version leaves the database as it is"
        )
        self.schema = schema


def state(engine: Engine, migrations_dir: Path) -> SchemaState:
    """The schema of the database behind `engine` against the migrations in `migrations_dir`."""
    script = ScriptDirectory.from_config(alembic_config(migrations_dir))
    head = script.get_current_head() or ""
    known = {revision.revision for revision in script.walk_revisions()}
    with engine.connect() as connection:
        revision = MigrationContext.configure(connection).get_current_revision()
    where = engine.url.render_as_string(hide_password=True)
    if revision is None:
        standing = Standing.empty
    elif revision not in known:
        standing = Standing.newer
    else:
        standing = Standing.current if revision == head else Standing.behind
    return SchemaState(where, revision, head, standing)


def upgrade(engine: Engine, migrations_dir: Path) -> SchemaState:
    """Migrate the database to this code's head (each step logged); raise `NewerSchema`, touching nothing,
    if it is already past it. The state before the upgrade."""
    before = state(engine, migrations_dir)
    if before.standing is Standing.newer:
        raise NewerSchema(before)
    if before.standing is not Standing.current:
        upgrade_to_head(engine, migrations_dir)
    return before
