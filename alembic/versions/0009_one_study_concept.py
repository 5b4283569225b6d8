"""Sweeps and tunings become one concept: a study (`studies`), its points (`study_points`) and the runs of
those (`study_runs`), with a sampler (grid, random, tpe). Every sweep and tuning is moved over, its points and
runs with it, so that /api/sweeps and /api/tunings answer as they did.

- A sweep keeps its id as `number` and as `id`; a tuning keeps its id as `number` and gets the `id` after every
  sweep id ever handed out (its tag, `tuning-<number>`, is unchanged). The ids of new studies come after every
  id either kind ever had, deleted ones included, and a new study's number is its id: a new sweep or tuning
  never takes the tag of one deleted with `keep_runs`.
- A sweep's points (a JSON list on the sweep) become one row each; its run at position p is point
  p // conditions under condition p % conditions. `total` counts points (a sweep's counted runs before).
- A tuning's evaluations become its points, with what Optuna was told (`constraints` is new: null for them).
  The Optuna study itself is no longer stored apart (`ilcrc.optuna.db`, the PostgreSQL schema `ilcrc_optuna`):
  a tuning's TPE sampler is rebuilt from these rows (`service/studies/tpe.py`), so those are not read any more
  (nor deleted: they may be removed by hand).

Downgrade moves every study back (sweeps and tunings by their numbers); a tuning's Optuna study is not
recreated, so the code of revision 0008 cannot go on with a tuning that was running.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-23
"""

from collections.abc import Sequence
from typing import Any

import sqlalchemy as sa
from alembic import op

revision: str = "0009"
down_revision: str | Sequence[str] | None = "0008"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

_COMMON = ("id", "name", "status", "created_at", "finished_at", "request", "total")
_TYPES: dict[str, Any] = {
    **{c: sa.String for c in ("name", "status", "kind", "sampler", "optuna_study", "study", "state", "error")},
    "created_at": sa.DateTime,
    "finished_at": sa.DateTime,
    "request": sa.JSON,
    "points": sa.JSON,
    "params": sa.JSON,
    "constraints": sa.JSON,
    "value": sa.Float,
    "feasible": sa.Boolean,
}


def _table(name: str, *columns: str) -> sa.TableClause:
    """A lightweight table of `columns`, typed as the migrations made them (integers unless `_TYPES` says)."""
    return sa.table(name, *(sa.column(c, _TYPES.get(c, sa.Integer)) for c in columns))


STUDIES = _table("studies", *_COMMON, "kind", "number", "sampler", "fed", "optuna_study")
POINTS = _table("study_points", "study_id", "number", "params", "state", "value", "constraints", "feasible", "error")
RUNS = _table("study_runs", "study_id", "point", "condition", "run_id")
SWEEPS = _table("sweeps", *_COMMON, "points", "fed")
SWEEP_RUNS = _table("sweep_runs", "sweep_id", "position", "run_id")
TUNINGS = _table("tunings", *_COMMON, "study", "asked")
EVALUATIONS = _table(
    "tuning_evaluations", "tuning_id", "number", "trial", "params", "state", "value", "feasible", "error"
)
TUNING_RUNS = _table("tuning_runs", "tuning_id", "number", "condition", "run_id")


def _study_columns() -> list[sa.Column]:
    return [
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("created_at", sa.DateTime(), nullable=False),
        sa.Column("finished_at", sa.DateTime(), nullable=True),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("total", sa.Integer(), nullable=False),
    ]


def upgrade() -> None:
    op.create_table(
        "studies",
        *_study_columns(),
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("sampler", sa.String(length=16), nullable=False),
        sa.Column("fed", sa.Integer(), nullable=False),
        sa.Column("optuna_study", sa.String(length=64), nullable=True),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_studies")),
        sqlite_autoincrement=True,
    )
    op.create_index(op.f("ix_studies_status"), "studies", ["status"])
    op.create_index(op.f("ix_studies_created_at"), "studies", ["created_at"])
    op.create_index("ix_studies_kind_number", "studies", ["kind", "number"])
    op.create_table(
        "study_points",
        sa.Column("study_id", sa.Integer(), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("params", sa.JSON(), nullable=False),
        sa.Column("state", sa.String(length=16), nullable=True),
        sa.Column("value", sa.Float(), nullable=True),
        sa.Column("constraints", sa.JSON(), nullable=True),
        sa.Column("feasible", sa.Boolean(), nullable=True),
        sa.Column("error", sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(
            ["study_id"], ["studies.id"], name=op.f("fk_study_points_study_id_studies"), ondelete="CASCADE"
        ),
        sa.PrimaryKeyConstraint("study_id", "number", name=op.f("pk_study_points")),
    )
    op.create_table(
        "study_runs",
        sa.Column("study_id", sa.Integer(), nullable=False),
        sa.Column("point", sa.Integer(), nullable=False),
        sa.Column("condition", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["study_id"], ["studies.id"], name=op.f("fk_study_runs_study_id_studies"), ondelete="CASCADE"
        ),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], name=op.f("fk_study_runs_run_id_runs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("study_id", "point", "condition", name=op.f("pk_study_runs")),
        sa.UniqueConstraint("run_id", name=op.f("uq_study_runs_run_id")),
    )
    bind = op.get_bind()
    sweeps_seen = _sequence(bind, "sweeps")
    _move_sweeps_up(bind)
    _move_tunings_up(bind, offset=sweeps_seen)
    _set_sequence(bind, "studies", sweeps_seen + _sequence(bind, "tunings"))
    for table in ("tuning_runs", "tuning_evaluations", "tunings", "sweep_runs", "sweeps"):
        op.drop_table(table)


def _conditions(request: dict[str, Any]) -> int:
    return len(request.get("conditions") or []) or 1


def _common(row: Any) -> dict[str, Any]:
    return {column: getattr(row, column) for column in _COMMON}


def _move_sweeps_up(bind: sa.Connection) -> None:
    for sweep in bind.execute(sa.select(SWEEPS).order_by(SWEEPS.c.id)).all():
        study = _common(sweep) | {"kind": "sweep", "number": sweep.id, "sampler": sweep.request.get("sampling", "grid")}
        bind.execute(sa.insert(STUDIES), [study | {"total": len(sweep.points), "fed": sweep.fed, "optuna_study": None}])
        points = [{"study_id": sweep.id, "number": i, "params": params} for i, params in enumerate(sweep.points)]
        if points:
            bind.execute(sa.insert(POINTS), points)
        conditions = _conditions(sweep.request)
        links = bind.execute(sa.select(SWEEP_RUNS).where(SWEEP_RUNS.c.sweep_id == sweep.id)).all()
        rows = [
            {
                "study_id": sweep.id,
                "point": r.position // conditions,
                "condition": r.position % conditions,
                "run_id": r.run_id,
            }
            for r in links
        ]
        if rows:
            bind.execute(sa.insert(RUNS), rows)


def _move_tunings_up(bind: sa.Connection, *, offset: int) -> None:
    for tuning in bind.execute(sa.select(TUNINGS).order_by(TUNINGS.c.id)).all():
        study_id = offset + tuning.id
        fed = tuning.asked * _conditions(tuning.request)
        study = _common(tuning) | {"id": study_id, "kind": "tuning", "number": tuning.id, "sampler": "tpe"}
        bind.execute(sa.insert(STUDIES), [study | {"fed": fed, "optuna_study": tuning.study}])
        evaluations = bind.execute(sa.select(EVALUATIONS).where(EVALUATIONS.c.tuning_id == tuning.id)).all()
        points = [
            {
                "study_id": study_id,
                "number": e.number,
                "params": e.params,
                "state": e.state,
                "value": e.value,
                "constraints": None,
                "feasible": e.feasible,
                "error": e.error,
            }
            for e in evaluations
        ]
        if points:
            bind.execute(sa.insert(POINTS), points)
        links = bind.execute(sa.select(TUNING_RUNS).where(TUNING_RUNS.c.tuning_id == tuning.id)).all()
        rows = [{"study_id": study_id, "point": r.number, "condition": r.condition, "run_id": r.run_id} for r in links]
        if rows:
            bind.execute(sa.insert(RUNS), rows)


def _sequence(bind: sa.Connection, table: str) -> int:
    """The largest id `table`'s sequence ever handed out (0 if none), deleted rows' included."""
    if bind.dialect.name == "sqlite":
        seen = bind.execute(sa.text("SELECT seq FROM sqlite_sequence WHERE name = :t"), {"t": table}).scalar()
    else:
        name = bind.execute(sa.text("SELECT pg_get_serial_sequence(:t, 'id')"), {"t": table}).scalar()
        last, called = bind.execute(sa.text(f"SELECT last_value, is_called FROM {name}")).one()
        seen = last if called else 0
    return int(seen or 0)


def _set_sequence(bind: sa.Connection, table: str, value: int) -> None:
    """Make `table`'s next id `value` + 1 (or more, if it has rows beyond that)."""
    value = max(value, int(bind.execute(sa.text(f"SELECT coalesce(max(id), 0) FROM {table}")).scalar() or 0))
    if value == 0:
        return
    if bind.dialect.name == "sqlite":
        if (
            bind.execute(
                sa.text("UPDATE sqlite_sequence SET seq = :v WHERE name = :t"), {"v": value, "t": table}
            ).rowcount
            == 0
        ):
            bind.execute(sa.text("INSERT INTO sqlite_sequence (name, seq) VALUES (:t, :v)"), {"v": value, "t": table})
    else:
        bind.execute(sa.text("SELECT setval(pg_get_serial_sequence(:t, 'id'), :v, true)"), {"t": table, "v": value})


def downgrade() -> None:
    op.create_table(
        "sweeps",
        *_study_columns(),
        sa.Column("points", sa.JSON(), nullable=False),
        sa.Column("fed", sa.Integer(), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_sweeps")),
        sqlite_autoincrement=True,
    )
    op.create_index(op.f("ix_sweeps_status"), "sweeps", ["status"])
    op.create_index(op.f("ix_sweeps_created_at"), "sweeps", ["created_at"])
    op.create_table(
        "sweep_runs",
        sa.Column("sweep_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.Integer(), nullable=False),
        sa.Column("run_id", sa.Integer(), nullable=False),
        sa.ForeignKeyConstraint(
            ["sweep_id"], ["sweeps.id"], name=op.f("fk_sweep_runs_sweep_id_sweeps"), ondelete="CASCADE"
        ),
        sa.ForeignKeyConstraint(["run_id"], ["runs.id"], name=op.f("fk_sweep_runs_run_id_runs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("sweep_id", "position", name=op.f("pk_sweep_runs")),
        sa.UniqueConstraint("run_id", name=op.f("uq_sweep_runs_run_id")),
    )
    op.create_table(
        "tunings",
        *_study_columns(),
        sa.Column("study", sa.String(length=64), nullable=False),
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
    bind = op.get_bind()
    for study in bind.execute(sa.select(STUDIES).order_by(STUDIES.c.id)).all():
        _move_down(bind, study)
    seen = _sequence(bind, "studies")  # no number either kind had is handed out again
    _set_sequence(bind, "sweeps", seen)
    _set_sequence(bind, "tunings", seen)
    op.drop_table("study_runs")
    op.drop_table("study_points")
    op.drop_table("studies")


def _move_down(bind: sa.Connection, study: Any) -> None:
    """One study back into `sweeps` or `tunings` under its number, with its points and runs."""
    points = bind.execute(sa.select(POINTS).where(POINTS.c.study_id == study.id).order_by(POINTS.c.number)).all()
    links = bind.execute(sa.select(RUNS).where(RUNS.c.study_id == study.id)).all()
    row = _common(study) | {"id": study.number}
    conditions = _conditions(study.request)
    if study.kind == "sweep":
        params = [p.params for p in points]
        bind.execute(sa.insert(SWEEPS), [row | {"points": params, "total": len(params) * conditions, "fed": study.fed}])
        rows = [
            {"sweep_id": study.number, "position": r.point * conditions + r.condition, "run_id": r.run_id}
            for r in links
        ]
        table = SWEEP_RUNS
    else:
        bind.execute(sa.insert(TUNINGS), [row | {"study": study.optuna_study or "", "asked": len(points)}])
        evaluations = [
            {
                "tuning_id": study.number,
                "number": p.number,
                "trial": p.number,
                "params": p.params,
                "state": p.state,
                "value": p.value,
                "feasible": p.feasible,
                "error": p.error,
            }
            for p in points
        ]
        if evaluations:
            bind.execute(sa.insert(EVALUATIONS), evaluations)
        rows = [
            {"tuning_id": study.number, "number": r.point, "condition": r.condition, "run_id": r.run_id} for r in links
        ]
        table = TUNING_RUNS
    if rows:
        bind.execute(sa.insert(table), rows)
