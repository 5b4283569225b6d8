"""Data access (keyword-only arguments) for runs and for studies (sweeps and tunings: their points, the runs of
those and the scores of the runs as the store holds them); the only module that issues SQL."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any, cast

import numpy as np
from sqlalchemy import ColumnElement, Integer, LargeBinary, Select, Table, and_, func, insert, select, update
from sqlalchemy.engine import CursorResult, Result
from sqlalchemy.orm import InstrumentedAttribute, Session, selectinload

from .codec import unpack, unpack_series
from .conditions import condition_of
from .errors import NotFound
from .models import (
    SINGLE,
    AxisSeries,
    Run,
    RunAnalysis,
    RunAxis,
    RunKind,
    RunStatus,
    RunTag,
    Study,
    StudyPoint,
    StudyRun,
    StudyStatus,
    Trial,
)
from .outcome import METRICS, SIGNALS, Outcome
from .studies.scores import Score

__all__ = [
    "ACTIVE",
    "LIVE_OR_DONE",
    "SORT_KEYS",
    "RunFilter",
    "active_runs_by_study",
    "active_study_runs",
    "add_measured_run",
    "add_point",
    "add_run",
    "count_active",
    "count_by_status",
    "count_runs",
    "create_measured_run",
    "create_run",
    "create_study",
    "delete_run",
    "delete_study",
    "finish_measured",
    "finish_study",
    "finished_runs",
    "get_run",
    "get_study",
    "link_study_run",
    "list_runs",
    "list_studies",
    "mark_cancelled",
    "mark_failed",
    "mark_started",
    "newest_per_scheme",
    "ping",
    "queued_runs",
    "read_analysis",
    "read_metrics",
    "read_signals",
    "read_trial",
    "requeue_running",
    "room_for_runs",
    "run_facets",
    "running_measured",
    "running_studies",
    "search_text",
    "store_analysis",
    "store_measured_trials",
    "store_outcome",
    "study_by_id",
    "study_point",
    "study_points",
    "study_run_scores",
    "update_run",
]

SORT_KEYS: dict[str, tuple[InstrumentedAttribute[Any], ...]] = {
    "id": (Run.id,),
    "created_at": (Run.created_at,),
    "name": (Run.name,),
    "status": (Run.status,),
    "scheme": (Run.family, Run.mode, Run.models, Run.error_path),
    "condition": (Run.condition,),
    "final_mse": (Run.final_mse,),
    "min_mse": (Run.min_mse,),
    "mean_effort": (Run.mean_effort,),
}
ACTIVE = (RunStatus.queued, RunStatus.running)
LIVE_OR_DONE = (RunStatus.queued, RunStatus.running, RunStatus.done)


def _now() -> datetime:
    return datetime.now(UTC)


def create_run(session: Session, **fields: Any) -> Run:
    """A new queued run (committed); `fields` as `add_run`'s."""
    run = add_run(session, **fields)
    session.commit()
    return run


def add_run(
    session: Session,
    *,
    spec: dict[str, Any],
    scheme: dict[str, Any],
    trials: int,
    engine_version: str,
    name: str,
    tags: Sequence[str],
    notes: str,
    spec_version: int | None = None,
) -> Run:
    """A new queued run in the session's transaction (flushed, so it has its id; not committed); `spec_version`
    the format of a validated `spec` (`engine.SPEC_VERSION`, `RunSpec.given`), None for a raw one."""
    run = Run(
        name=name,
        notes=notes,
        status=RunStatus.queued,
        created_at=_now(),
        spec=spec,
        spec_version=spec_version,
        trials=trials,
        trials_done=0,
        engine_version=engine_version,
        family=scheme.get("family", "internal-model"),
        mode=scheme["mode"],
        models=scheme.get("models", 0),  # a baseline family has no internal models or error path
        error_path=scheme.get("error_path", ""),
        condition=condition_of(spec),
        search_text=search_text(name, tags, notes),
        tag_rows=_tag_rows(tags),
    )
    session.add(run)
    session.flush()
    return run


def _tag_rows(tags: Sequence[str]) -> list[RunTag]:
    unique = list(dict.fromkeys(tags))
    return [RunTag(tag=tag, position=i) for i, tag in enumerate(unique)]


def get_run(session: Session, *, run_id: int) -> Run:
    """The run, or NotFound."""
    run = session.get(Run, run_id, populate_existing=True)
    if run is None:
        raise NotFound(f"run {run_id} not found")
    return run


@dataclass(frozen=True, kw_only=True)
class RunFilter:
    """What a list of runs is narrowed to (every given field at once; None: any).

    `q`: words that must each appear in the name, a tag or the notes (case-insensitive; "#12" is run 12);
    `origin`: "single" (launched on its own), "sweep", "tuning" or "study" (either); `since`/`until`: the
    creation time; `final_mse_min`/`final_mse_max`: bounds on the final MSE (runs without one are left out);
    `ids`: only these runs; `kind`: "simulated" or "measured" (trials from a rig)."""

    ids: Sequence[int] | None = None
    q: str | None = None
    status: str | None = None
    kind: str | None = None
    family: str | None = None
    mode: str | None = None
    models: int | None = None
    error_path: str | None = None
    tag: str | None = None
    condition: str | None = None
    origin: str | None = None
    since: datetime | None = None
    until: datetime | None = None
    final_mse_min: float | None = None
    final_mse_max: float | None = None


def _of_origin(origin: str) -> ColumnElement[bool]:
    """Runs launched on their own ("single"), made by a sweep or a tuning, or by either ("study"): the stored
    `Run.origin`, an indexed equality (it was an anti-join over `study_runs` that read every run, migration
    0013)."""
    return Run.origin != SINGLE if origin == "study" else Run.origin == origin


def _like(word: str) -> str:
    """`word` as a LIKE pattern that matches it anywhere, its own % and _ taken literally."""
    return "%" + word.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_") + "%"


def search_text(name: str, tags: Sequence[str], notes: str) -> str:
    """What a search looks through: the name, the tags and the notes, lower case (`runs.search_text`)."""
    return "\n".join([name, *tags, notes]).lower()


def _found(word: str) -> ColumnElement[bool]:
    """Runs whose name, notes or a tag hold `word` (case-insensitive), or run N for "#N"."""
    if word.startswith("#") and word[1:].isdigit():
        return Run.id == int(word[1:])
    return Run.search_text.like(_like(word.lower()), escape="\\")


def _filtered(query: Select[Any], f: RunFilter) -> Select[Any]:
    """`query` narrowed to the runs `f` lets through."""
    equal: tuple[tuple[InstrumentedAttribute[Any], Any], ...] = (
        (Run.status, f.status),
        (Run.kind, f.kind),
        (Run.family, f.family),
        (Run.mode, f.mode),
        (Run.models, f.models),
        (Run.error_path, f.error_path),
        (Run.condition, f.condition),
    )
    for column, value in equal:
        if value is not None:
            query = query.where(column == value)
    if f.ids is not None:
        query = query.where(Run.id.in_(list(f.ids)))
    for word in (f.q or "").split():
        query = query.where(_found(word))
    if f.tag is not None:
        query = query.where(Run.id.in_(select(RunTag.run_id).where(RunTag.tag == f.tag)))
    if f.origin is not None:
        query = query.where(_of_origin(f.origin))
    bounds: tuple[tuple[InstrumentedAttribute[Any], Any, Any], ...] = (
        (Run.created_at, f.since, f.until),
        (Run.final_mse, f.final_mse_min, f.final_mse_max),
    )
    for column, low, high in bounds:
        if low is not None:
            query = query.where(column >= low)
        if high is not None:
            query = query.where(column <= high)
    return query


def list_runs(
    session: Session, *, filters: RunFilter = RunFilter(), sort: str = "-created_at", limit: int = 50, offset: int = 0
) -> tuple[list[Run], int]:
    """A page of the runs `filters` lets through, sorted by `sort` (a key of SORT_KEYS, "-" for descending;
    ties newest first, runs without a value last either way), and how many match in all."""
    count = session.scalar(_filtered(select(func.count(Run.id)), filters)) or 0
    order = [_ordered(column, descending=sort.startswith("-")) for column in SORT_KEYS[sort.removeprefix("-")]]
    # the page's ids first: sorting ids alone keeps the specs out of the sort (10 000 of them at a year's runs)
    page = _filtered(select(Run.id), filters).order_by(*order, Run.id.desc()).limit(limit).offset(offset)
    ids = list(session.scalars(page).all())
    # the tags in a second query: joined in, each run's columns (its spec) came once per tag (100 runs: 10.0 ms
    # against 7.3 ms on PostgreSQL, 6.5 against 5.7 on SQLite)
    chosen = select(Run).options(selectinload(Run.tag_rows)).where(Run.id.in_(ids))
    rows = {run.id: run for run in session.scalars(chosen).all()}
    return [rows[i] for i in ids], count


def _ordered(column: InstrumentedAttribute[Any], *, descending: bool) -> ColumnElement[Any]:
    """`column` in the order asked for, runs without a value last; NULLS LAST only where a value can be missing,
    so that a column's index still serves the order (PostgreSQL's DESC is NULLS FIRST: the runs view's default
    sort, newest first, would otherwise sort every run to find a page)."""
    ordered = column.desc() if descending else column.asc()
    return ordered.nulls_last() if column.nullable else ordered


def count_runs(session: Session) -> int:
    """Every stored run."""
    return session.scalar(select(func.count(Run.id))) or 0


def run_facets(session: Session) -> dict[str, list[dict[str, Any]]]:
    """Every tag and every condition with how many runs carry it, by name."""
    tags = session.execute(select(RunTag.tag, func.count()).group_by(RunTag.tag).order_by(RunTag.tag)).all()
    conditions = session.execute(
        select(Run.condition, func.count()).group_by(Run.condition).order_by(Run.condition)
    ).all()
    return {
        "tags": [{"tag": tag, "count": n} for tag, n in tags],
        "conditions": [{"condition": condition, "count": n} for condition, n in conditions],
    }


def newest_per_scheme(session: Session, *, filters: RunFilter, by_condition: bool = False) -> list[Run]:
    """The newest run of each scheme (family, mode, models, error path; and condition with `by_condition`)
    among those `filters` lets through that did not fail or get cancelled: the latest complete set of a
    preset. In id order."""
    keys = [Run.family, Run.mode, Run.models, Run.error_path, *([Run.condition] if by_condition else [])]
    newest = _filtered(select(func.max(Run.id)), filters).where(Run.status.in_(LIVE_OR_DONE)).group_by(*keys)
    return list(session.scalars(select(Run).where(Run.id.in_(newest)).order_by(Run.id)).all())


def update_run(
    session: Session,
    *,
    run: Run,
    name: str | None = None,
    tags: Sequence[str] | None = None,
    notes: str | None = None,
) -> Run:
    """Change the run's name, tags or notes (the given ones)."""
    if name is not None:
        run.name = name
    if notes is not None:
        run.notes = notes
    if tags is not None:
        run.tag_rows = _tag_rows(tags)
    run.search_text = search_text(run.name, run.tags, run.notes)
    session.commit()
    return run


def delete_run(session: Session, *, run: Run) -> None:
    """Delete the run with its metrics and signals."""
    session.delete(run)
    session.commit()


def count_active(session: Session) -> int:
    """Simulated runs queued or running (a measured run streamed by a bridge takes no worker)."""
    query = select(func.count()).where(Run.status.in_(ACTIVE), Run.kind == RunKind.simulated)
    return session.scalar(query) or 0


_RUN_CREATION_LOCK = 0x696C637263  # "ilcrc": the key of PostgreSQL's advisory lock on creating runs


def room_for_runs(session: Session, *, limit: int) -> int:
    """How many runs this transaction may create without more than `limit` queued or running: it takes the
    run-creation lock first, held until it commits or rolls back, so that two transactions cannot both
    count the same room (on PostgreSQL an advisory lock, which nothing else waits for; SQLite's write
    transactions are one at a time already)."""
    if session.get_bind().dialect.name == "postgresql":
        session.execute(select(func.pg_advisory_xact_lock(_RUN_CREATION_LOCK)))
    return limit - count_active(session)


def count_by_status(session: Session) -> dict[str, int]:
    """How many runs there are of each status (statuses without runs are left out)."""
    rows = session.execute(select(Run.status, func.count()).group_by(Run.status)).all()
    return {str(status): int(count) for status, count in rows}


def ping(session: Session) -> None:
    """One round trip to the database (raises if it cannot answer)."""
    session.execute(select(1)).scalar_one()


def _transition(session: Session, run_id: int, allowed: Sequence[str], **values: Any) -> bool:
    """Set `values` if the run's status is one of `allowed`; whether it was."""
    result = session.execute(update(Run).where(Run.id == run_id, Run.status.in_(allowed)).values(**values))
    session.commit()
    return _rowcount(result) == 1


def mark_started(session: Session, *, run_id: int) -> bool:
    """queued -> running."""
    return _transition(session, run_id, [RunStatus.queued], status=RunStatus.running, started_at=_now())


def mark_failed(session: Session, *, run_id: int, error: str) -> bool:
    """queued | running -> failed with `error`."""
    return _transition(session, run_id, ACTIVE, status=RunStatus.failed, error=error, finished_at=_now())


def mark_cancelled(session: Session, *, run_id: int) -> bool:
    """queued | running -> cancelled."""
    return _transition(session, run_id, ACTIVE, status=RunStatus.cancelled, finished_at=_now())


def store_outcome(session: Session, *, run_id: int, outcome: Outcome, started_at: datetime | None = None) -> bool:
    """running -> done, with every trial's metrics and signals (one transaction); or, given the `started_at`
    of a start the store did not take in time, queued -> done, started then."""
    run = session.get(Run, run_id, populate_existing=True)
    allowed = (RunStatus.running, RunStatus.queued) if started_at is not None else (RunStatus.running,)
    if run is None or run.status not in allowed:
        session.rollback()
        return False
    if run.status == RunStatus.queued:
        run.started_at = started_at
    _insert_outcome(session, run_id, outcome)
    run.status = RunStatus.done
    run.finished_at = _now()
    run.trials_done = len(outcome.trials)
    run.engine_version = outcome.engine_version
    for key, value in outcome.summary.items():
        setattr(run, key, value)
    session.commit()
    return True


def _insert_outcome(session: Session, run_id: int, outcome: Outcome, *, after: int = 0, axes: bool = True) -> None:
    """The outcome's rows for `run_id`, its trials numbered from after + 1 (the run's axes too, if `axes`)."""
    connection = session.connection()  # Core inserts: the ORM's bulk path costs 0.2 s of key checks on 800 rows
    tables = [
        (RunAxis, [{**row, "run_id": run_id} for row in outcome.axes] if axes else []),
        (Trial, [{**row, "run_id": run_id, "trial": row["trial"] + after} for row in outcome.trials]),
        (AxisSeries, [{**row, "run_id": run_id, "first": row["first"] + after} for row in outcome.series]),
    ]
    for model, rows in tables:
        if rows:
            connection.execute(insert(cast(Table, model.__table__)), rows)


def add_measured_run(
    session: Session,
    *,
    design: Run,
    trials: int,
    name: str,
    tags: Sequence[str],
    notes: str,
    measurement: dict[str, Any],
) -> Run:
    """A measured run of `design`'s spec, running from now, without trials yet (flushed, not committed)."""
    run = add_run(
        session,
        spec=design.spec,
        spec_version=design.spec_version,
        scheme={"mode": design.mode, "models": design.models, "error_path": design.error_path},
        trials=trials,
        engine_version=design.engine_version,
        name=name,
        tags=tags,
        notes=notes,
    )
    run.kind, run.design_run_id, run.measurement = RunKind.measured, design.id, measurement
    run.status, run.started_at, run.slowest_mode = RunStatus.running, _now(), design.slowest_mode
    session.flush()
    return run


def store_measured_trials(session: Session, *, run: Run, outcome: Outcome, measurement: dict[str, Any]) -> None:
    """Append the outcome's trials to a running measured run (after its `trials_done`), refresh its summary from
    every stored trial, and replace its `measurement` (committed)."""
    _append_trials(session, run, outcome, measurement)
    session.commit()


def create_measured_run(
    session: Session, *, design: Run, outcome: Outcome, measurement: dict[str, Any], **labels: Any
) -> Run:
    """A finished measured run of `design` with every trial of `outcome`, in one transaction; `labels` are
    `add_measured_run`'s name, tags and notes."""
    run = add_measured_run(session, design=design, trials=len(outcome.trials), measurement=measurement, **labels)
    _append_trials(session, run, outcome, measurement)
    run.status, run.finished_at = RunStatus.done, _now()
    session.commit()
    return run


def _append_trials(session: Session, run: Run, outcome: Outcome, measurement: dict[str, Any]) -> None:
    _insert_outcome(session, run.id, outcome, after=run.trials_done, axes=run.trials_done == 0)
    run.trials_done += len(outcome.trials)
    first = session.scalar(select(Trial.mse).where(Trial.run_id == run.id, Trial.trial == 1))
    final = session.scalar(select(Trial.mse).where(Trial.run_id == run.id, Trial.trial == run.trials_done))
    least, effort = session.execute(
        select(func.min(Trial.mse), func.avg(Trial.effort)).where(Trial.run_id == run.id)
    ).one()
    run.first_mse, run.final_mse, run.min_mse, run.mean_effort = first, final, least, effort
    run.measurement = measurement
    session.flush()


def finish_measured(session: Session, *, run: Run, measurement: dict[str, Any]) -> None:
    """A running measured run is done with the trials it has (`trials` becomes that count), or failed, `ended` its
    error, when it has none (a run without a trial has no metrics to show; committed)."""
    run.finished_at, run.measurement = _now(), measurement
    if run.trials_done:
        run.status, run.trials = RunStatus.done, run.trials_done
    else:
        run.status, run.error = RunStatus.failed, f"no trial was measured: {measurement.get('ended')}"
    session.commit()


def requeue_running(session: Session) -> list[int]:
    """Put every running simulated run back in the queue (the service stopped under it): as if it had never
    started, so that its partial progress is forgotten; the ids, oldest first. A running measured run has no job
    to run again (`running_measured`)."""
    running = select(Run.id).where(Run.status == RunStatus.running, Run.kind == RunKind.simulated)
    ids = list(session.scalars(running.order_by(Run.id)).all())
    session.execute(
        update(Run)
        .where(Run.id.in_(ids), Run.status == RunStatus.running)
        .values(status=RunStatus.queued, started_at=None, trials_done=0)
    )
    session.commit()
    return ids


def running_measured(session: Session) -> list[Run]:
    """The measured runs still running (streamed by a bridge), oldest first."""
    query = select(Run).where(Run.status == RunStatus.running, Run.kind == RunKind.measured).order_by(Run.id)
    return list(session.scalars(query).all())


def _rowcount(result: Result[Any]) -> int:
    """Rows an UPDATE matched (its result is a CursorResult, which the generic type does not say)."""
    return cast(CursorResult[Any], result).rowcount


def queued_runs(session: Session) -> list[tuple[Run, bool]]:
    """Runs waiting to run, oldest first, each with whether a study owns it."""
    owned = select(StudyRun.run_id).where(StudyRun.run_id == Run.id).exists()
    rows = session.execute(select(Run, owned).where(Run.status == RunStatus.queued).order_by(Run.id)).all()
    return [(run, bool(in_study)) for run, in_study in rows]


def _axes(session: Session, run_id: int) -> dict[str, RunAxis]:
    return {a.axis: a for a in session.scalars(select(RunAxis).where(RunAxis.run_id == run_id)).all()}


def read_metrics(session: Session, *, run: Run) -> dict[str, Any]:
    """Per-trial series of a run (empty until it is done): overall and per axis."""
    trials = session.execute(
        select(Trial.mse, Trial.effort, Trial.peak).where(Trial.run_id == run.id).order_by(Trial.trial)
    ).all()
    rows = session.execute(
        select(AxisSeries.axis, AxisSeries.series, AxisSeries.data)
        .where(AxisSeries.run_id == run.id, AxisSeries.series.in_(METRICS))
        .order_by(AxisSeries.axis, AxisSeries.first)
    ).all()
    blobs: dict[str, dict[str, list[bytes]]] = {}
    for name, series, data in rows:
        blobs.setdefault(name, {key: [] for key in METRICS})[series].append(data)
    outputs = {name: meta.outputs for name, meta in _axes(session, run.id).items()} if blobs else {}
    axes = {  # a row per batch of trials, joined; MSE per channel (trials, outputs) channel-major
        name: {
            key: unpack_series(b"".join(parts), (-1, outputs[name]) if key == "mse_channels" else (-1,)).T.tolist()
            for key, parts in metric.items()
        }
        for name, metric in blobs.items()
    }
    return {
        "trials_done": len(trials),
        "trials": run.trials,
        "mse": [t.mse for t in trials],
        "effort": [t.effort for t in trials],
        "peak": [t.peak for t in trials],
        "axes": axes,
    }


def read_trial(session: Session, *, run: Run, k: int) -> dict[str, Any]:
    """Signals r, y, u, e of trial k (1-based) per axis, channel-major; NotFound if not stored."""
    dt, signals = read_signals(session, run=run, k=k)
    out = {axis: {name: x.T.tolist() for name, x in sig.items()} for axis, sig in signals.items()}
    return {"trial": k, "trials": run.trials, "dt": dt, "axes": out}


def _holding(first: int, last: int) -> ColumnElement[bool]:
    """The series rows that hold a trial of first..last (1-based)."""
    return and_(AxisSeries.first <= last, AxisSeries.first + AxisSeries.trials > first)


def read_signals(session: Session, *, run: Run, k: int) -> tuple[float, dict[str, dict[str, np.ndarray]]]:
    """dt and per axis r, y, u, e of trial k (1-based) as arrays (N, channels); NotFound if not stored. Trial k's
    bytes are sliced out of each signal's blob in SQL (`codec`), so a read costs one trial, not the run."""
    run_id = run.id
    axes = _axes(session, run_id)
    size = func.length(AxisSeries.data, type_=Integer) // AxisSeries.trials
    trial_k = func.substr(AxisSeries.data, (k - AxisSeries.first) * size + 1, size, type_=LargeBinary)
    rows = session.execute(
        select(AxisSeries.axis, AxisSeries.series, trial_k)
        .where(AxisSeries.run_id == run_id, AxisSeries.series.in_(SIGNALS), _holding(k, k))
        .order_by(AxisSeries.axis)
    ).all()
    if not rows:
        raise NotFound(f"trial {k} of run {run_id} not found (the run has {run.trials_done} stored trials)")
    read: dict[str, dict[str, np.ndarray]] = {}
    for name, series, data in rows:
        read.setdefault(name, {})[series] = unpack_series(data, (axes[name].samples, -1))
    out = {
        name: {"r": unpack(axes[name].r, (axes[name].samples, axes[name].outputs))}
        | {key: signals[key] for key in SIGNALS}
        for name, signals in read.items()
    }
    return next(iter(axes.values())).dt, out


def read_errors(session: Session, *, run_id: int, first: int, last: int) -> tuple[float, dict[str, np.ndarray]]:
    """dt and e of trials first..last (1-based) per axis, (K, N, m); NotFound if none is stored."""
    get_run(session, run_id=run_id)
    axes = _axes(session, run_id)
    rows = session.execute(
        select(AxisSeries.axis, AxisSeries.first, AxisSeries.trials, AxisSeries.data)
        .where(AxisSeries.run_id == run_id, AxisSeries.series == "e", _holding(first, last))
        .order_by(AxisSeries.axis, AxisSeries.first)
    ).all()
    if not rows:
        raise NotFound(f"trials {first}..{last} of run {run_id} not found")
    errors: dict[str, list[np.ndarray]] = {}
    for name, start, count, data in rows:
        e = unpack_series(data, (count, axes[name].samples, axes[name].outputs))
        errors.setdefault(name, []).append(e[max(first, start) - start : last - start + 1])
    return next(iter(axes.values())).dt, {axis: np.concatenate(e) for axis, e in errors.items()}


def finished_runs(session: Session) -> list[dict[str, Any]]:
    """Done runs, newest first, as the viewer lists them."""
    rows = session.scalars(select(Run).where(Run.status == RunStatus.done).order_by(Run.id.desc())).all()
    return [{"id": r.id, "name": r.name, "status": r.status, "trials": r.trials} for r in rows]


def read_analysis(session: Session, *, run_id: int, engine_version: str) -> dict[str, Any] | None:
    """The stored design analysis of the run if this engine version computed it, else None."""
    return session.scalar(
        select(RunAnalysis.report).where(RunAnalysis.run_id == run_id, RunAnalysis.engine_version == engine_version)
    )


def store_analysis(session: Session, *, run_id: int, engine_version: str, report: dict[str, Any]) -> bool:
    """Store (or replace) the run's design analysis; False if the run has gone meanwhile."""
    if session.get(Run, run_id) is None:
        session.rollback()
        return False
    session.merge(RunAnalysis(run_id=run_id, engine_version=engine_version, created_at=_now(), report=report))
    session.commit()
    return True


def create_study(
    session: Session,
    *,
    kind: str,
    sampler: str,
    name: str,
    request: dict[str, Any],
    total: int,
    points: Sequence[dict[str, Any]],
    optuna_study: str | None = None,
) -> Study:
    """A new running study of `total` points, `points` (their params) stored now; numbered by its id
    (committed)."""
    study = Study(
        kind=kind,
        number=0,
        sampler=sampler,
        name=name,
        status=StudyStatus.running,
        created_at=_now(),
        request=request,
        total=total,
        fed=0,
        optuna_study=optuna_study,
    )
    session.add(study)
    session.flush()
    study.number = study.id
    if points:
        rows = [{"study_id": study.id, "number": i, "params": params} for i, params in enumerate(points)]
        session.execute(insert(StudyPoint), rows)
    session.commit()
    return study


def get_study(session: Session, *, kind: str, number: int) -> Study:
    """The `kind` study numbered `number` (its id in the API), read afresh, or NotFound."""
    query = select(Study).where(Study.kind == kind, Study.number == number)
    found = session.scalar(query.execution_options(populate_existing=True))
    if found is None:
        raise NotFound(f"{kind} {number} not found")
    return found


def study_by_id(session: Session, *, study_id: int) -> Study:
    """The study with the table's id `study_id`, read afresh, or NotFound."""
    found = session.get(Study, study_id, populate_existing=True)
    if found is None:
        raise NotFound(f"study {study_id} not found")
    return found


def list_studies(session: Session, *, kind: str, limit: int, offset: int) -> tuple[list[Study], int]:
    """A page of the `kind` studies, newest first, and how many there are."""
    count = session.scalar(select(func.count()).where(Study.kind == kind)) or 0
    query = select(Study).where(Study.kind == kind).order_by(Study.id.desc()).limit(limit).offset(offset)
    return list(session.scalars(query).all()), count


def running_studies(session: Session) -> list[Study]:
    """The running studies, oldest first."""
    query = select(Study).where(Study.status == StudyStatus.running).order_by(Study.id)
    return list(session.scalars(query.execution_options(populate_existing=True)).all())


def finish_study(session: Session, *, study_id: int, status: StudyStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    result = session.execute(
        update(Study)
        .where(Study.id == study_id, Study.status == StudyStatus.running)
        .values(status=status, finished_at=_now())
    )
    session.commit()
    return _rowcount(result) == 1


def delete_study(session: Session, *, study: Study, keep_runs: bool) -> None:
    """Delete the study with its points (its link rows go with it), and its runs unless `keep_runs`: those kept
    are single runs from then on (committed)."""
    if keep_runs:
        session.execute(update(Run).where(Run.id.in_(_runs_of(study.id))).values(origin=SINGLE))
    else:
        for run in session.scalars(select(Run).where(Run.id.in_(_runs_of(study.id)))).all():
            session.delete(run)
    session.delete(study)
    session.commit()


def study_points(session: Session, *, study_id: int, told: bool | None = None) -> list[StudyPoint]:
    """The study's points in order of number (`told`: only those told, or only those not yet)."""
    query = select(StudyPoint).where(StudyPoint.study_id == study_id)
    if told is not None:
        query = query.where(StudyPoint.state.is_not(None) if told else StudyPoint.state.is_(None))
    return list(session.scalars(query.order_by(StudyPoint.number)).all())


def study_point(session: Session, *, study_id: int, number: int) -> StudyPoint:
    """Point `number` of the study, or NotFound."""
    found = session.get(StudyPoint, (study_id, number))
    if found is None:
        raise NotFound(f"point {number} of study {study_id} not found")
    return found


def add_point(session: Session, *, study_id: int, number: int, params: dict[str, Any]) -> StudyPoint:
    """Point `number` of the study (not committed)."""
    point = StudyPoint(study_id=study_id, number=number, params=params)
    session.add(point)
    return point


def link_study_run(session: Session, *, study: Study, point: int, condition: int, run: Run) -> None:
    """Make `run` the study's run of `point` under `condition`, and count it fed (not committed)."""
    session.add(StudyRun(study_id=study.id, point=point, condition=condition, run_id=run.id))
    run.origin = study.kind
    study.fed += 1


def _runs_of(study_id: int) -> Any:
    return select(StudyRun.run_id).where(StudyRun.study_id == study_id)


def active_study_runs(session: Session, *, study_id: int) -> list[int]:
    """Ids of the study's runs that are queued or running."""
    query = select(Run.id).where(Run.id.in_(_runs_of(study_id)), Run.status.in_(ACTIVE))
    return list(session.scalars(query).all())


def active_runs_by_study(session: Session) -> dict[int, int]:
    """{study id: its runs queued or running} of the studies that have any."""
    rows = session.execute(
        select(StudyRun.study_id, func.count())
        .join(Run, Run.id == StudyRun.run_id)
        .where(Run.status.in_(ACTIVE))
        .group_by(StudyRun.study_id)
    ).all()
    return {study_id: count for study_id, count in rows}


def study_run_scores(session: Session, *, study_id: int, target: float) -> dict[tuple[int, int], tuple[int, Score]]:
    """{(point, condition): (run_id, Score)} of the study's runs that exist (a deleted run has no entry).

    trials_to_target is one aggregate query over the stored per-trial MSE (the first trial at or below
    `target` x the first trial's), so reading a study costs two queries whatever its size."""
    rows = session.execute(
        select(
            StudyRun.point,
            StudyRun.condition,
            Run.id,
            Run.status,
            Run.error,
            Run.final_mse,
            Run.first_mse,
            Run.mean_effort,
            Run.slowest_mode,
        )
        .join(Run, Run.id == StudyRun.run_id)
        .where(StudyRun.study_id == study_id)
    ).all()
    reached = dict(
        session.execute(
            select(Trial.run_id, func.min(Trial.trial))
            .join(StudyRun, and_(StudyRun.run_id == Trial.run_id, StudyRun.study_id == study_id))
            .join(Run, Run.id == Trial.run_id)
            .where(Run.status == RunStatus.done, Trial.mse <= target * Run.first_mse)
            .group_by(Trial.run_id)
        ).all()
    )
    out: dict[tuple[int, int], tuple[int, Score]] = {}
    for point, condition, run_id, status, error, final, first, effort, mode in rows:
        done = status == RunStatus.done
        score = Score(
            status=status,
            final_mse=final if done else None,
            first_mse=first if done else None,
            mean_effort=effort if done else None,
            trials_to_target=reached.get(run_id) if done else None,
            slowest_mode=mode,
            error=error,
        )
        out[point, condition] = (run_id, score)
    return out
