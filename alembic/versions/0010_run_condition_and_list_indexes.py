"""What the runs list filters and searches by, in columns of `runs` written for every stored run: its condition
label (`service.conditions`: its rig effects, true plant and noise, from the spec) and its search text (name,
tags and notes in lower case, one LIKE instead of three); and the indexes that keep the list fast at tens of
thousands of runs: the tag filter reads `run_tags` by (tag, run_id) alone (replacing the index on tag), the
scheme filter and sort read one index.

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-20
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0010"
down_revision: str | Sequence[str] | None = "0009"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_BATCH = 1000
_DESIGN_MODEL = "design model"
"""`service.conditions.DESIGN_MODEL` at this revision: the label of a run simulated on its design model."""


def upgrade() -> None:
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:  # should SQLite rebuild it
        batch.add_column(sa.Column("condition", sa.String(length=300), nullable=False, server_default=_DESIGN_MODEL))
        batch.add_column(sa.Column("search_text", sa.Text(), nullable=False, server_default=""))
        batch.create_index(batch.f("ix_runs_condition"), ["condition"], unique=False)
        batch.create_index("ix_runs_scheme", ["family", "mode", "models", "error_path"], unique=False)
    with op.batch_alter_table("run_tags") as batch:
        batch.create_index("ix_run_tags_tag_run_id", ["tag", "run_id"], unique=False)
        batch.drop_index("ix_run_tags_tag")  # the new index serves every read of it
    _write_columns()


_RUNS = sa.table(
    "runs",
    sa.column("id", sa.Integer()),
    sa.column("name", sa.String()),
    sa.column("notes", sa.Text()),
    sa.column("spec", sa.JSON()),
    sa.column("condition", sa.String()),
    sa.column("search_text", sa.Text()),
)
_TAGS = sa.table("run_tags", sa.column("run_id", sa.Integer()), sa.column("tag", sa.String()), sa.column("position"))


def _write_columns() -> None:
    """Every stored run's condition and search text, a batch of runs at a time (the specs of 10 000 runs at
    once would be read into memory whole)."""
    connection = op.get_bind()
    write = (
        _RUNS.update()
        .where(_RUNS.c.id == sa.bindparam("run"))
        .values(condition=sa.bindparam("label"), search_text=sa.bindparam("text"))
    )
    last = 0
    while True:
        rows = connection.execute(
            sa.select(_RUNS.c.id, _RUNS.c.name, _RUNS.c.notes, _RUNS.c.spec)
            .where(_RUNS.c.id > last)
            .order_by(_RUNS.c.id)
            .limit(_BATCH)
        ).all()
        if not rows:
            return
        # imported here, not at the top: alembic loads every revision script to find the head (`ilcrc db current`,
        # `db check`), and these modules import the engine (2 s of CPU), which only a stored run's label needs
        from ilcrc.service.conditions import condition_of
        from ilcrc.service.repository import search_text

        last = rows[-1].id
        tags: dict[int, list[str]] = {}
        for run_id, tag in connection.execute(
            sa.select(_TAGS.c.run_id, _TAGS.c.tag)
            .where(_TAGS.c.run_id.between(rows[0].id, last))
            .order_by(_TAGS.c.run_id, _TAGS.c.position)
        ):
            tags.setdefault(run_id, []).append(tag)
        values = [
            {
                "run": run.id,
                "label": condition_of(run.spec or {}),
                "text": search_text(run.name or "", tags.get(run.id, []), run.notes or ""),
            }
            for run in rows
        ]
        connection.execute(write, values)


def downgrade() -> None:
    with op.batch_alter_table("run_tags") as batch:
        batch.create_index("ix_run_tags_tag", ["tag"], unique=False)
        batch.drop_index("ix_run_tags_tag_run_id")
    with op.batch_alter_table("runs", table_kwargs={"sqlite_autoincrement": True}) as batch:
        batch.drop_index("ix_runs_scheme")
        batch.drop_index(batch.f("ix_runs_condition"))
        batch.drop_column("search_text")
        batch.drop_column("condition")
