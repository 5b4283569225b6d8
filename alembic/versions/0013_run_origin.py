"""Where a run came from, in a column of `runs` (issue 28): `origin` is "sweep" or "tuning" for a run a study
made (the kind of the study that links it in `study_runs`) and "single" for one launched on its own. The runs
list's origin filter was a NOT EXISTS over `study_runs`: "single runs" read every run of the filter's status to
find the few hundred with no study, 7 ms at 10 000 runs on PostgreSQL for the count alone. On an indexed column
it is an equality.

The upgrade fills the column in one UPDATE from `study_runs` and `studies`; the downgrade drops it (the links it
was filled from are still there).

Revision ID: 0013
Revises: 0012
Create Date: 2026-12-24
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0013"
down_revision: str | Sequence[str] | None = "0012"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_RUNS = sa.table("runs", sa.column("id", sa.Integer()), sa.column("origin", sa.String()))
_LINKS = sa.table("study_runs", sa.column("study_id", sa.Integer()), sa.column("run_id", sa.Integer()))
_STUDIES = sa.table("studies", sa.column("id", sa.Integer()), sa.column("kind", sa.String()))


def upgrade() -> None:
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:  # should SQLite rebuild it
        batch.add_column(sa.Column("origin", sa.String(length=8), nullable=False, server_default="single"))
        batch.create_index(batch.f("ix_runs_origin"), ["origin"], unique=False)
    kind = (
        sa.select(_STUDIES.c.kind)
        .join(_LINKS, _LINKS.c.study_id == _STUDIES.c.id)
        .where(_LINKS.c.run_id == _RUNS.c.id)
        .scalar_subquery()
    )
    op.execute(_RUNS.update().where(_RUNS.c.id.in_(sa.select(_LINKS.c.run_id))).values(origin=kind))


def downgrade() -> None:
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:
        batch.drop_index(batch.f("ix_runs_origin"))
        batch.drop_column("origin")
