"""Measured runs (issue 29): a run's kind, "simulated" (every earlier run) or "measured" (trials from a rig, through
`ilcrc rig bridge` or an uploaded file), the design run it was measured against (null once that run is deleted), and
what the measurement says about itself (its source, its rules, the trials it lost or held, why it ended). Every
stored run stays as it was, of kind "simulated".

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-23
"""

from collections.abc import Callable, Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0011"
down_revision: str | Sequence[str] | None = "0010"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _keeping_the_id_sequence(change: Callable[[], None]) -> None:
    """Run `change`, which on SQLite rebuilds `runs` (a foreign key needs it): the rebuilt table keeps AUTOINCREMENT,
    and its sequence is put back where it was, so that the id of a deleted newest run is still never reused."""
    bind = op.get_bind()
    sqlite = bind.dialect.name == "sqlite"
    seq = bind.exec_driver_sql("SELECT seq FROM sqlite_sequence WHERE name = 'runs'").scalar() if sqlite else None
    change()
    if seq is not None:
        bind.exec_driver_sql("UPDATE sqlite_sequence SET seq = ? WHERE name = 'runs' AND seq < ?", (seq, seq))


def upgrade() -> None:
    _keeping_the_id_sequence(_add)


def downgrade() -> None:
    _keeping_the_id_sequence(_drop)


def _add() -> None:
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:
        batch.add_column(sa.Column("kind", sa.String(length=16), nullable=False, server_default="simulated"))
        batch.add_column(sa.Column("design_run_id", sa.Integer(), nullable=True))
        batch.add_column(sa.Column("measurement", sa.JSON(), nullable=True))
        batch.create_index(batch.f("ix_runs_kind"), ["kind"], unique=False)
        batch.create_index(batch.f("ix_runs_design_run_id"), ["design_run_id"], unique=False)
        batch.create_foreign_key(
            batch.f("fk_runs_design_run_id_runs"), "runs", ["design_run_id"], ["id"], ondelete="SET NULL"
        )


def _drop() -> None:
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:
        batch.drop_constraint(batch.f("fk_runs_design_run_id_runs"), type_="foreignkey")
        batch.drop_index(batch.f("ix_runs_design_run_id"))
        batch.drop_index(batch.f("ix_runs_kind"))
        batch.drop_column("measurement")
        batch.drop_column("design_run_id")
        batch.drop_column("kind")
