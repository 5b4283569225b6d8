"""The scheme family of a run: "internal-model" (the paper's, every earlier run) or a classical baseline.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-15
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0004"
down_revision: str | Sequence[str] | None = "0003"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("runs") as batch:
        batch.add_column(sa.Column("family", sa.String(length=16), nullable=False, server_default="internal-model"))
        batch.create_index(batch.f("ix_runs_family"), ["family"], unique=False)


def downgrade() -> None:
    with op.batch_alter_table("runs") as batch:
        batch.drop_index(batch.f("ix_runs_family"))
        batch.drop_column("family")
