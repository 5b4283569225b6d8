"""Tunings, their evaluations and the runs of those (the Optuna study itself is stored apart:
`studies.optuna_storage`).

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-15
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | Sequence[str] | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "tunings",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("created_at", sa.DateTime(), nullable=False),
        sa.Column("finished_at", sa.DateTime(), nullable=True),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("study", sa.String(length=64), nullable=False),
        sa.Column("total", sa.Integer(), nullable=False),
        sa.Column("asked", sa.Integer(), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_tunings")),
        sqlite_autoincrement=True,
    )
    op.create_index(op.f("ix_tunings_status"), "tunings", ["status"])
    op.create_index(op.f("ix_tunings_created_at"), "tunings", ["created_at"])
    op.create_table(
        "tuning_evaluations",
        sa.Column("tuning_id", sa.Integer(), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("trial", sa.Integer(), nullable=False),
        sa.Column("params", sa.JSON(), nullable=False),
        sa.Column("state", sa.String(length=16), nullable=True),
        sa.Column("value", sa.Float(), nullable=True),
        sa.Column("feasible", sa.Boolean(), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["tuning_id"], ["tunings.id"], name=op.f("fk_tuning_evaluations_tuning_id_tunings"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("tuning_id", "number", name=op.f("pk_tuning_evaluations")),
    )
    op.create_table(
        "tuning_runs",
        sa.Column("tuning_id", sa.Integer(), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("condition", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["tuning_id"], ["tunings.id"], name=op.f("fk_tuning_runs_tuning_id_tunings"), ondelete="CASCADE"
        ),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], name=op.f("fk_tuning_runs_run_id_runs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("tuning_id", "number", "condition", name=op.f("pk_tuning_runs")),
        sa.UniqueConstraint("run_id", name=op.f("uq_tuning_runs_run_id")),
    )


def downgrade() -> None:
    op.drop_table("tuning_runs")
    op.drop_table("tuning_evaluations")
    op.drop_table("tunings")
