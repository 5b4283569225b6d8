"""Run ids are never reused: the runs table gets SQLite's AUTOINCREMENT.

Without it SQLite hands the id of a deleted newest run to the next one, which then inherits links,
bookmarks and live progress meant for the old run. SQLite can only add AUTOINCREMENT by rebuilding the
table; batch mode copies every row (ids included) into the new table, and SQLite's sequence starts
from the largest id copied. Foreign keys are off while it runs (`db.upgrade_to_head`), so the rebuild
does not cascade to the runs' tags, axes and trials. Other databases keep their own sequences, which
never reuse an id.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-15
"""

from collections.abc import Sequence

from alembic import op

revision: str = "0002"
down_revision: str | Sequence[str] | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _rebuild_runs(*, autoincrement: bool) -> None:
    if op.get_bind().dialect.name != "sqlite":
        return
    with op.batch_alter_table("runs", recreate="always", table_kwargs={"sqlite_autoincrement": autoincrement}):
        pass


def upgrade() -> None:
    _rebuild_runs(autoincrement=True)


def downgrade() -> None:
    _rebuild_runs(autoincrement=False)
