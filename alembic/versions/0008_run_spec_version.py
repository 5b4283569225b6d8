"""A run stores the spec as the API validated it (`RunSpec.given`), with its format's version
(`engine.SPEC_VERSION`; NULL for the raw specs every earlier run stored), and its family in up to 64 characters
(16 was enforced on PostgreSQL, shorter than a family's name may be). SQLite changes a column's type by
rebuilding the table, so the rebuild keeps AUTOINCREMENT (revision 0002) and copies every row, ids included.

Revision ID: 0008
Revises: 0007
Create Date: 2026-12-20
"""

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0008"
down_revision: str | Sequence[str] | None = "0007"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _runs() -> Any:
    """The runs table in batch mode (SQLite's rebuild with AUTOINCREMENT kept)."""
    return op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True})


def upgrade() -> None:
    with _runs() as batch:
        batch.add_column(sa.Column("spec_version", sa.Integer(), nullable=True))
        batch.alter_column(
            "family", existing_type=sa.String(length=16), type_=sa.String(length=64), existing_nullable=False
        )


def downgrade() -> None:
    with _runs() as batch:
        batch.alter_column(
            "family", existing_type=sa.String(length=64), type_=sa.String(length=16), existing_nullable=False
        )
        batch.drop_column("spec_version")
