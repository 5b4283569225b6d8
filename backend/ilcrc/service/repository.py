"""Data access for runs (keyword-only arguments); with `studies.store` (sweeps), the only module that issues SQL."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any, cast

import numpy as np
from sqlalchemy import Table, func, insert, select, update
from sqlalchemy.engine import CursorResult, Result
from sqlalchemy.orm import InstrumentedAttribute, Session, undefer

from .codec import unpack
from .errors import NotFound
from .models import Run, RunAnalysis, RunAxis, RunKind, RunStatus, RunTag, Trial, TrialAxis
from .outcome import Outcome

__all__ = [
    "ACTIVE",
    "SORT_KEYS",
    "add_measured_run",
    "add_run",
    "count_active",
    "create_measured_run",
    "create_run",
    "delete_run",
    "fail_running",
    "finish_measured",
    "finished_runs",
    "get_run",
    "list_runs",
    "mark_cancelled",
    "mark_failed",
    "mark_started",
    "queued_runs",
    "read_analysis",
    "read_metrics",
    "read_signals",
    "read_trial",
    "store_analysis",
    "store_measured_trials",
    "store_outcome",
    "update_run",
]

SORT_KEYS: dict[str, InstrumentedAttribute[Any]] = {
    "created_at": Run.created_at,
    "name": Run.name,
    "final_mse": Run.final_mse,
    "status": Run.status,
}
ACTIVE = (RunStatus.queued, RunStatus.running)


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


def list_runs(
    session: Session,
    *,
    status: str | None = None,
    mode: str | None = None,
    models: int | None = None,
    error_path: str | None = None,
    tag: str | None = None,
    sort: str = "-created_at",
    limit: int = 50,
    offset: int = 0,
) -> tuple[list[Run], int]:
    """A page of runs matching every given filter, and how many match in all."""
    query = select(Run)
    for column, value in ((Run.status, status), (Run.mode, mode), (Run.models, models), (Run.error_path, error_path)):
        if value is not None:
            query = query.where(column == value)
    if tag is not None:
        query = query.where(Run.id.in_(select(RunTag.run_id).where(RunTag.tag == tag)))
    count = session.scalar(select(func.count()).select_from(query.subquery())) or 0
    column = SORT_KEYS[sort.removeprefix("-")]
    order = column.desc() if sort.startswith("-") else column.asc()
    rows = session.scalars(query.order_by(order, Run.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), count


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


def store_outcome(session: Session, *, run_id: int, outcome: Outcome) -> bool:
    """running -> done, with every trial's metrics and signals (one transaction)."""
    run = session.get(Run, run_id, populate_existing=True)
    if run is None or run.status != RunStatus.running:
        session.rollback()
        return False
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
    tables = [(Trial, outcome.trials), (TrialAxis, outcome.trial_axes)]
    for model, rows in [(RunAxis, outcome.axes if axes else []), *tables]:
        if rows:
            values = [
                {**row, "run_id": run_id} | ({"trial": row["trial"] + after} if "trial" in row else {}) for row in rows
            ]
            connection.execute(insert(cast(Table, model.__table__)), values)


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


def fail_running(session: Session, *, error: str) -> int:
    """Mark every running run failed with `error` (the service stopped under it); how many there were."""
    result = session.execute(
        update(Run)
        .where(Run.status == RunStatus.running)
        .values(status=RunStatus.failed, finished_at=_now(), error=error)
    )
    session.commit()
    return _rowcount(result)


def _rowcount(result: Result[Any]) -> int:
    """Rows an UPDATE matched (its result is a CursorResult, which the generic type does not say)."""
    return cast(CursorResult[Any], result).rowcount


def queued_runs(session: Session) -> list[Run]:
    """Runs waiting to run, oldest first."""
    return list(session.scalars(select(Run).where(Run.status == RunStatus.queued).order_by(Run.id)).all())


def read_metrics(session: Session, *, run: Run) -> dict[str, Any]:
    """Per-trial series of a run (empty until it is done): overall and per axis."""
    trials = session.execute(
        select(Trial.mse, Trial.effort, Trial.peak).where(Trial.run_id == run.id).order_by(Trial.trial)
    ).all()
    rows = session.execute(  # columns, not entities: 600 ORM objects cost 5 ms of a 7 ms read
        select(TrialAxis.axis, TrialAxis.mse, TrialAxis.mse_channels, TrialAxis.effort, TrialAxis.peak)
        .where(TrialAxis.run_id == run.id)
        .order_by(TrialAxis.axis, TrialAxis.trial)
    ).all()
    axes: dict[str, dict[str, list[Any]]] = {}
    for name, mse, mse_channels, effort, peak in rows:
        axis = axes.setdefault(name, {"mse": [], "mse_channels": [], "effort": [], "peak": []})
        axis["mse"].append(mse)
        axis["mse_channels"].append(mse_channels)
        axis["effort"].append(effort)
        axis["peak"].append(peak)
    for axis in axes.values():
        axis["mse_channels"] = [list(ch) for ch in zip(*axis["mse_channels"], strict=True)]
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


def read_signals(session: Session, *, run: Run, k: int) -> tuple[float, dict[str, dict[str, np.ndarray]]]:
    """dt and per axis r, y, u, e of trial k (1-based) as arrays (N, channels); NotFound if not stored."""
    run_id = run.id
    axes = {a.axis: a for a in session.scalars(select(RunAxis).where(RunAxis.run_id == run_id)).all()}
    rows = session.scalars(
        select(TrialAxis)
        .options(undefer(TrialAxis.y), undefer(TrialAxis.u), undefer(TrialAxis.e))
        .where(TrialAxis.run_id == run_id, TrialAxis.trial == k)
        .order_by(TrialAxis.axis)
    ).all()
    if not rows:
        raise NotFound(f"trial {k} of run {run_id} not found (the run has {run.trials_done} stored trials)")
    out: dict[str, dict[str, np.ndarray]] = {}
    for row in rows:
        meta = axes[row.axis]
        out_shape, in_shape = (meta.samples, meta.outputs), (meta.samples, meta.inputs)
        out[row.axis] = {
            "r": unpack(meta.r, out_shape),
            "y": unpack(row.y, out_shape),
            "u": unpack(row.u, in_shape),
            "e": unpack(row.e, out_shape),
        }
    return next(iter(axes.values())).dt, out


def read_errors(session: Session, *, run_id: int, first: int, last: int) -> tuple[float, dict[str, np.ndarray]]:
    """dt and e of trials first..last (1-based) per axis, (K, N, m); NotFound if none is stored."""
    get_run(session, run_id=run_id)
    axes = {a.axis: a for a in session.scalars(select(RunAxis).where(RunAxis.run_id == run_id)).all()}
    rows = session.scalars(
        select(TrialAxis)
        .options(undefer(TrialAxis.e))
        .where(TrialAxis.run_id == run_id, TrialAxis.trial >= first, TrialAxis.trial <= last)
        .order_by(TrialAxis.axis, TrialAxis.trial)
    ).all()
    if not rows:
        raise NotFound(f"trials {first}..{last} of run {run_id} not found")
    errors: dict[str, list[np.ndarray]] = {}
    for row in rows:
        meta = axes[row.axis]
        errors.setdefault(row.axis, []).append(unpack(row.e, (meta.samples, meta.outputs)))
    return next(iter(axes.values())).dt, {axis: np.stack(e) for axis, e in errors.items()}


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
