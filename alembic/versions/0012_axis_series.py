"""One blob per axis and series (issue 31): every trial's signals y, u, e and metrics (MSE, MSE per channel,
effort, peak) of an axis of a run in one row of `axis_series` each, instead of a `trial_axes` row per trial and
axis (600 rows of three blobs for the gantry's default run). A series is the bare little-endian float64 bytes,
trial-major (`service/codec.py`), so that a reader slices one trial out in SQL. The per-trial metrics over all
axes (`trials`) stay one row per trial: studies query them in SQL.

The upgrade rewrites the stored runs in batches of one: each run's series are written in a transaction of its
own, which commits before the next run begins. A run stays readable throughout: its `trial_axes` rows are only
read, never changed, until every run has its series, and the last step drops `trial_axes` in the transaction
that moves the revision to 0012. So the code of revision 0011 still reads every run while the rewrite goes on,
and the code of 0012 only starts once it is done. A killed upgrade leaves revision 0011 with some runs moved and
the rest as they were; the next upgrade moves the rest, and moves again any run whose trial count changed
meanwhile (a measured run still streaming trials), so no run is ever half-moved or missing a trial.

The downgrade writes `trial_axes` back from the series (signals as zlib streams at level 0, as before) in one
transaction.

Revision ID: 0012
Revises: 0011
Create Date: 2026-12-24
"""

import zlib
from collections.abc import Sequence
from itertools import groupby
from typing import Any

import numpy as np
import sqlalchemy as sa
from alembic import op

revision: str = "0012"
down_revision: str | Sequence[str] | None = "0011"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

SIGNALS = ("y", "u", "e")
SCALARS = ("mse", "effort", "peak")
DTYPE = np.dtype("<f8")

TRIAL_AXES = sa.table(
    "trial_axes",
    *(sa.column(c, sa.Integer) for c in ("run_id", "trial")),
    sa.column("axis", sa.String),
    *(sa.column(c, sa.Float) for c in SCALARS),
    sa.column("mse_channels", sa.JSON),
    *(sa.column(c, sa.LargeBinary) for c in SIGNALS),
)
SERIES = sa.table(
    "axis_series",
    *(sa.column(c, sa.Integer) for c in ("run_id", "first", "trials")),
    *(sa.column(c, sa.String) for c in ("axis", "series")),
    sa.column("data", sa.LargeBinary),
)


def upgrade() -> None:
    bind = op.get_bind()
    if not sa.inspect(bind).has_table("axis_series"):  # else a killed upgrade made it
        op.create_table(
            "axis_series",
            sa.Column("run_id", sa.Integer(), nullable=False),
            sa.Column("axis", sa.String(length=8), nullable=False),
            sa.Column("series", sa.String(length=16), nullable=False),
            sa.Column("first", sa.Integer(), nullable=False),
            sa.Column("trials", sa.Integer(), nullable=False),
            sa.Column("data", sa.LargeBinary(), nullable=False),
            sa.ForeignKeyConstraint(
                ["run_id"], ["runs.id"], name=op.f("fk_axis_series_run_id_runs"), ondelete="CASCADE"
            ),
            sa.PrimaryKeyConstraint("run_id", "axis", "series", "first", name=op.f("pk_axis_series")),
        )
    bind.commit()
    for run_id in _not_moved(bind):
        _move(bind, run_id)
        bind.commit()
    op.drop_table("trial_axes")


def _not_moved(bind: sa.Connection) -> list[int]:
    """The runs with `trial_axes` rows and not as many trials in their series (none, for a run not moved yet)."""
    rows = sa.select(TRIAL_AXES.c.run_id, sa.func.count().label("rows")).group_by(TRIAL_AXES.c.run_id).subquery()
    moved = (
        sa.select(SERIES.c.run_id, sa.func.sum(SERIES.c.trials).label("rows"))
        .where(SERIES.c.series == "e")
        .group_by(SERIES.c.run_id)
        .subquery()
    )
    query = (
        sa.select(rows.c.run_id)
        .outerjoin(moved, moved.c.run_id == rows.c.run_id)
        .where(sa.func.coalesce(moved.c.rows, 0) != rows.c.rows)
        .order_by(rows.c.run_id)
    )
    return list(bind.scalars(query))


def _move(bind: sa.Connection, run_id: int) -> None:
    """Run `run_id`'s `trial_axes` rows as series: per axis, one row per series and run of consecutive trials."""
    bind.execute(SERIES.delete().where(SERIES.c.run_id == run_id))
    rows = bind.execute(
        sa.select(TRIAL_AXES).where(TRIAL_AXES.c.run_id == run_id).order_by(TRIAL_AXES.c.axis, TRIAL_AXES.c.trial)
    ).all()
    values: list[dict[str, Any]] = []
    for axis, of_axis in groupby(rows, key=lambda row: row.axis):
        for chunk in _consecutive(list(of_axis)):
            head = {"run_id": run_id, "axis": axis, "first": chunk[0].trial, "trials": len(chunk)}
            signals = {s: b"".join(_raw(zlib.decompress(getattr(row, s))) for row in chunk) for s in SIGNALS}
            metrics = {s: _raw([getattr(row, s) for row in chunk]) for s in (*SCALARS, "mse_channels")}
            values += [head | {"series": s, "data": data} for s, data in (signals | metrics).items()]
    if values:
        bind.execute(SERIES.insert(), values)


def _consecutive(rows: list[Any]) -> list[list[Any]]:
    """`rows` (one axis's, by trial) split where a trial number is skipped."""
    chunks: list[list[Any]] = []
    for row in rows:
        if chunks and row.trial == chunks[-1][-1].trial + 1:
            chunks[-1].append(row)
        else:
            chunks.append([row])
    return chunks


def _raw(values: Any) -> bytes:
    """Float64 values (a zlib stream's native doubles, or a list) as a series' little-endian bytes."""
    array = np.frombuffer(values, dtype=np.float64) if isinstance(values, bytes) else np.asarray(values, np.float64)
    return array.astype(DTYPE).tobytes()


def downgrade() -> None:
    op.create_table(
        "trial_axes",
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.Column("trial", sa.Integer(), nullable=False),
        sa.Column("axis", sa.String(length=8), nullable=False),
        sa.Column("mse", sa.Float(), nullable=False),
        sa.Column("mse_channels", sa.JSON(), nullable=False),
        sa.Column("effort", sa.Float(), nullable=False),
        sa.Column("peak", sa.Float(), nullable=False),
        sa.Column("y", sa.LargeBinary(), nullable=False),
        sa.Column("u", sa.LargeBinary(), nullable=False),
        sa.Column("e", sa.LargeBinary(), nullable=False),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], name=op.f("fk_trial_axes_run_id_runs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("run_id", "trial", "axis", name=op.f("pk_trial_axes")),
    )
    bind = op.get_bind()
    blocks = bind.execute(sa.select(SERIES).order_by(SERIES.c.run_id, SERIES.c.axis, SERIES.c.first)).all()
    for _, block in groupby(blocks, key=lambda row: (row.run_id, row.axis, row.first)):
        series = {row.series: row for row in block}
        e = series["e"]
        per_trial = {s: np.frombuffer(row.data, DTYPE).reshape(e.trials, -1) for s, row in series.items()}
        values = [
            {"run_id": e.run_id, "trial": e.first + k, "axis": e.axis}
            | {s: float(per_trial[s][k, 0]) for s in SCALARS}
            | {"mse_channels": per_trial["mse_channels"][k].tolist()}
            | {s: zlib.compress(per_trial[s][k].astype(np.float64).tobytes(), level=0) for s in SIGNALS}
            for k in range(e.trials)
        ]
        bind.execute(TRIAL_AXES.insert(), values)
    op.drop_table("axis_series")
