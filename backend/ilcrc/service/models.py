"""The store (SQLAlchemy 2 ORM): runs, their tags, per-axis references, per-trial metrics, each axis's signals
and metrics of every trial in one blob per series, the design analysis of a run once it has been asked for,
and the studies (sweeps and tunings) with their points and the runs of those."""

from __future__ import annotations

import enum
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    MetaData,
    String,
    Text,
    TypeDecorator,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

__all__ = [
    "FINISHED",
    "SINGLE",
    "AxisSeries",
    "Base",
    "Run",
    "RunAnalysis",
    "RunAxis",
    "RunKind",
    "RunStatus",
    "RunTag",
    "Sampler",
    "Study",
    "StudyKind",
    "StudyPoint",
    "StudyRun",
    "StudyStatus",
    "Trial",
]

_NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    """One metadata for the models and for Alembic (constraint names fixed, as batch mode needs)."""

    metadata = MetaData(naming_convention=_NAMING)


class RunStatus(enum.StrEnum):
    """A run's life: queued -> running -> done | failed | cancelled."""

    queued = "queued"
    running = "running"
    done = "done"
    failed = "failed"
    cancelled = "cancelled"


FINISHED = frozenset({RunStatus.done, RunStatus.failed, RunStatus.cancelled})


class RunKind(enum.StrEnum):
    """Where a run's trials come from: the engine's simulation, or a rig (streamed by `ilcrc rig bridge`, or a
    file of measured trials), measured against the design of another run."""

    simulated = "simulated"
    measured = "measured"


SINGLE = "single"
"""The origin of a run launched on its own (`Run.origin`); a study's runs carry its StudyKind."""


class UTCDateTime(TypeDecorator[datetime]):
    """Stored as naive UTC (SQLite has no time zones), read back as aware UTC."""

    impl = DateTime
    cache_ok = True

    def process_bind_param(self, value: datetime | None, dialect: Any) -> datetime | None:
        return None if value is None else value.astimezone(UTC).replace(tzinfo=None)

    def process_result_value(self, value: datetime | None, dialect: Any) -> datetime | None:
        return None if value is None else value.replace(tzinfo=UTC)


class Run(Base):
    """A submitted run: the spec as validated, its status, times and summary. A measured run (`kind`) holds its
    design run's spec and points at that run (`design_run_id`)."""

    __tablename__ = "runs"
    __table_args__ = (
        Index("ix_runs_scheme", "family", "mode", "models", "error_path"),  # the scheme filter and sort
        {"sqlite_autoincrement": True},  # an id is never handed out twice, even after a delete
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(200), default="")
    notes: Mapped[str] = mapped_column(Text, default="")
    status: Mapped[str] = mapped_column(String(16), index=True, default=RunStatus.queued)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, index=True)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    family: Mapped[str] = mapped_column(
        String(64), index=True, default="internal-model", server_default="internal-model"
    )
    mode: Mapped[str] = mapped_column(String(8), index=True)
    models: Mapped[int] = mapped_column(Integer, index=True)
    error_path: Mapped[str] = mapped_column(String(16), index=True)
    condition: Mapped[str] = mapped_column(  # `conditions.condition_of(spec)`, written when the run is made
        String(300), index=True, default="design model", server_default="design model"
    )
    search_text: Mapped[str] = mapped_column(Text, default="", server_default="")  # name, tags, notes, lower case
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    spec_version: Mapped[int | None] = mapped_column(Integer)  # engine.SPEC_VERSION of a validated spec; None: raw
    trials: Mapped[int] = mapped_column(Integer)
    trials_done: Mapped[int] = mapped_column(Integer, default=0)
    engine_version: Mapped[str] = mapped_column(String(32))
    error: Mapped[str | None] = mapped_column(Text)
    first_mse: Mapped[float | None] = mapped_column(Float)
    final_mse: Mapped[float | None] = mapped_column(Float, index=True)
    min_mse: Mapped[float | None] = mapped_column(Float)
    mean_effort: Mapped[float | None] = mapped_column(Float)
    saturated_fraction: Mapped[float | None] = mapped_column(Float)  # a rig's drive clipped this much of a trial
    slowest_mode: Mapped[float | None] = mapped_column(Float)  # |z| of the design's slowest closed-loop mode
    kind: Mapped[str] = mapped_column(String(16), index=True, default=RunKind.simulated, server_default="simulated")
    design_run_id: Mapped[int | None] = mapped_column(ForeignKey("runs.id", ondelete="SET NULL"), index=True)
    origin: Mapped[str] = mapped_column(  # SINGLE, or the StudyKind of the study that made it (its `study_runs` row)
        String(8), index=True, default=SINGLE, server_default=SINGLE
    )
    measurement: Mapped[dict[str, Any] | None] = mapped_column(JSON)  # a measured run's source, rules and counts

    tag_rows: Mapped[list[RunTag]] = relationship(  # loaded when read: most reads of a run (metrics, trials,
        cascade="all, delete-orphan",
        passive_deletes=True,
        order_by="RunTag.position",  # events) need none
    )

    @property
    def tags(self) -> list[str]:
        return [t.tag for t in self.tag_rows]


class RunTag(Base):
    """One tag of a run (a table, so that runs can be filtered by tag in SQL)."""

    __tablename__ = "run_tags"
    __table_args__ = (Index("ix_run_tags_tag_run_id", "tag", "run_id"),)  # a tag's runs from the index alone

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    tag: Mapped[str] = mapped_column(String(100), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, default=0)


class RunAxis(Base):
    """One axis of a finished run: its sample time, sizes and reference r (N, m)."""

    __tablename__ = "run_axes"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    axis: Mapped[str] = mapped_column(String(8), primary_key=True)
    dt: Mapped[float] = mapped_column(Float)
    samples: Mapped[int] = mapped_column(Integer)
    outputs: Mapped[int] = mapped_column(Integer)
    inputs: Mapped[int] = mapped_column(Integer)
    r: Mapped[bytes] = mapped_column(LargeBinary)


class Trial(Base):
    """Metrics of trial k (1-based) over all axes: MSE, effort, peak |e|."""

    __tablename__ = "trials"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    trial: Mapped[int] = mapped_column(Integer, primary_key=True)
    mse: Mapped[float] = mapped_column(Float)
    effort: Mapped[float] = mapped_column(Float)
    peak: Mapped[float] = mapped_column(Float)


class AxisSeries(Base):
    """Every trial of one axis of a run in one blob: a signal (`y`, `e`: (trials, N, outputs); `u`: (trials, N,
    inputs)) or a per-trial metric (`mse`, `effort`, `peak`: (trials,); `mse_channels`: (trials, outputs)), as
    `codec.pack_series` lays it out, trial-major, so that a reader slices trial k's bytes out in SQL.

    A simulated run has one row per axis and series (`first` = 1). A measured run streamed in batches has one
    row per batch, `first` its first trial (1-based) and `trials` how many it holds."""

    __tablename__ = "axis_series"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    axis: Mapped[str] = mapped_column(String(8), primary_key=True)
    series: Mapped[str] = mapped_column(String(16), primary_key=True)
    first: Mapped[int] = mapped_column(Integer, primary_key=True)
    trials: Mapped[int] = mapped_column(Integer)
    data: Mapped[bytes] = mapped_column(LargeBinary)


class RunAnalysis(Base):
    """The design analysis of a run's spec (`engine.analyse`), as the engine `engine_version` computed it."""

    __tablename__ = "run_analyses"

    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), primary_key=True)
    engine_version: Mapped[str] = mapped_column(String(32))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)
    report: Mapped[dict[str, Any]] = mapped_column(JSON)


class StudyStatus(enum.StrEnum):
    """A study's life: running (its points being fed as runs, or asked and told) -> done | cancelled."""

    running = "running"
    done = "done"
    cancelled = "cancelled"


class StudyKind(enum.StrEnum):
    """Which resource of the API shows a study: a sweep (its points drawn when it is created: `/api/sweeps`)
    or a tuning (its points asked one by one from the outcomes so far: `/api/tunings`). Each kind numbers
    its studies (`Study.number`), and every run of one carries the tag `<kind>-<number>`."""

    sweep = "sweep"
    tuning = "tuning"


class Sampler(enum.StrEnum):
    """How a study's points are chosen: every combination of the fields' values (`grid`), seeded draws
    (`random`), both when the study is created; or Optuna's seeded TPE, one point at a time (`tpe`)."""

    grid = "grid"
    random = "random"
    tpe = "tpe"


class Study(Base):
    """A study of the run spec: the request as validated, its sampler, and its points (`StudyPoint`), each
    run under every condition of the request (`StudyRun`).

    `number` is its id in the API (`/api/sweeps/{number}`, `/api/tunings/{number}`): its `id` for every study
    made since revision 0009, and the id the sweep or tuning had before then for older ones. `total` is the
    points it is to have, `fed` the runs created so far: run position p is point p // conditions under
    condition p % conditions, created in order of position. `optuna_study` names a TPE study's Optuna study
    (kept in memory and rebuilt from the points: `studies.tpe`)."""

    __tablename__ = "studies"
    __table_args__ = (
        Index("ix_studies_kind_number", "kind", "number"),
        {"sqlite_autoincrement": True},  # an id is never handed out twice, even after a delete
    )

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    kind: Mapped[str] = mapped_column(String(16))
    number: Mapped[int] = mapped_column(Integer)
    sampler: Mapped[str] = mapped_column(String(16))
    name: Mapped[str] = mapped_column(String(200), default="")
    status: Mapped[str] = mapped_column(String(16), index=True, default=StudyStatus.running)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, index=True)
    finished_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    total: Mapped[int] = mapped_column(Integer)
    fed: Mapped[int] = mapped_column(Integer, default=0)
    optuna_study: Mapped[str | None] = mapped_column(String(64))


class StudyPoint(Base):
    """Point `number` of a study: its params, and once its runs have ended, what a TPE sampler was told:
    `state` (complete | fail), `value`, the `constraints` (feasible when all are <= 0; null for points told
    before revision 0009), whether it met them (`feasible`) and why it failed (`error`)."""

    __tablename__ = "study_points"

    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"), primary_key=True)
    number: Mapped[int] = mapped_column(Integer, primary_key=True)
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    state: Mapped[str | None] = mapped_column(String(16))
    value: Mapped[float | None] = mapped_column(Float)
    constraints: Mapped[list[float] | None] = mapped_column(JSON)
    feasible: Mapped[bool | None] = mapped_column(Boolean)
    error: Mapped[str | None] = mapped_column(Text)


class StudyRun(Base):
    """The run of a study's point `point` under condition `condition` (the row goes with the run or the
    study)."""

    __tablename__ = "study_runs"

    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"), primary_key=True)
    point: Mapped[int] = mapped_column(Integer, primary_key=True)
    condition: Mapped[int] = mapped_column(Integer, primary_key=True)
    run_id: Mapped[int] = mapped_column(ForeignKey("runs.id", ondelete="CASCADE"), unique=True)
