"""Data access for sweeps (keyword-only arguments): the sweep rows, the runs of their points, and the
scores of those runs as the store holds them."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import and_, func, select, update
from sqlalchemy.orm import Session

from ..errors import NotFound
from ..models import Run, RunStatus, Sweep, SweepRun, SweepStatus, Trial
from ..repository import ACTIVE
from .scores import Score

__all__ = [
    "active_runs",
    "count_active",
    "create_sweep",
    "delete_sweep",
    "finish_sweep",
    "get_sweep",
    "link_run",
    "list_sweeps",
    "run_scores",
    "running_sweeps",
]


def _now() -> datetime:
    return datetime.now(UTC)


def create_sweep(
    session: Session, *, name: str, request: dict[str, Any], points: list[dict[str, Any]], total: int
) -> Sweep:
    """A new running sweep with no runs yet (committed)."""
    sweep = Sweep(
        name=name, status=SweepStatus.running, created_at=_now(), request=request, points=points, total=total, fed=0
    )
    session.add(sweep)
    session.commit()
    return sweep


def get_sweep(session: Session, *, sweep_id: int) -> Sweep:
    """The sweep, or NotFound."""
    sweep = session.get(Sweep, sweep_id, populate_existing=True)
    if sweep is None:
        raise NotFound(f"sweep {sweep_id} not found")
    return sweep


def list_sweeps(session: Session, *, limit: int, offset: int) -> tuple[list[Sweep], int]:
    """A page of sweeps, newest first, and how many there are."""
    count = session.scalar(select(func.count()).select_from(Sweep)) or 0
    rows = session.scalars(select(Sweep).order_by(Sweep.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), count


def running_sweeps(session: Session) -> list[int]:
    """Ids of the sweeps still feeding or waiting for their runs, oldest first."""
    return list(session.scalars(select(Sweep.id).where(Sweep.status == SweepStatus.running).order_by(Sweep.id)))


def link_run(session: Session, *, sweep: Sweep, run: Run) -> None:
    """Make `run` the sweep's run at position `sweep.fed`, and count it fed (not committed)."""
    session.add(SweepRun(sweep_id=sweep.id, position=sweep.fed, run_id=run.id))
    sweep.fed += 1


def _runs_of(sweep_id: int) -> Any:
    return select(SweepRun.run_id).where(SweepRun.sweep_id == sweep_id)


def count_active(session: Session, *, sweep_id: int) -> int:
    """The sweep's runs that are queued or running."""
    query = select(func.count()).select_from(Run).where(Run.id.in_(_runs_of(sweep_id)), Run.status.in_(ACTIVE))
    return session.scalar(query) or 0


def active_runs(session: Session, *, sweep_id: int) -> list[int]:
    """Ids of the sweep's runs that are queued or running."""
    return list(session.scalars(select(Run.id).where(Run.id.in_(_runs_of(sweep_id)), Run.status.in_(ACTIVE))))


def finish_sweep(session: Session, *, sweep_id: int, status: SweepStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    result = session.execute(
        update(Sweep)
        .where(Sweep.id == sweep_id, Sweep.status == SweepStatus.running)
        .values(status=status, finished_at=_now())
    )
    session.commit()
    return bool(getattr(result, "rowcount", 0) == 1)


def delete_sweep(session: Session, *, sweep: Sweep, keep_runs: bool) -> None:
    """Delete the sweep, and its runs unless `keep_runs` (committed)."""
    if not keep_runs:
        for run in session.scalars(select(Run).where(Run.id.in_(_runs_of(sweep.id)))).all():
            session.delete(run)
    session.delete(sweep)
    session.commit()


def run_scores(session: Session, *, sweep: Sweep, target: float) -> dict[int, tuple[int, Score]]:
    """{position: (run_id, Score)} of the sweep's runs that exist (a deleted run has no entry).

    trials_to_target is one aggregate query over the stored per-trial MSE (the first trial at or below
    `target` x the first trial's), so reading a sweep costs two queries whatever its size."""
    rows = session.execute(
        select(
            SweepRun.position,
            Run.id,
            Run.status,
            Run.error,
            Run.final_mse,
            Run.first_mse,
            Run.mean_effort,
            Run.slowest_mode,
        )
        .join(Run, Run.id == SweepRun.run_id)
        .where(SweepRun.sweep_id == sweep.id)
    ).all()
    reached = dict(
        session.execute(
            select(Trial.run_id, func.min(Trial.trial))
            .join(SweepRun, and_(SweepRun.run_id == Trial.run_id, SweepRun.sweep_id == sweep.id))
            .join(Run, Run.id == Trial.run_id)
            .where(Run.status == RunStatus.done, Trial.mse <= target * Run.first_mse)
            .group_by(Trial.run_id)
        ).all()
    )
    out: dict[int, tuple[int, Score]] = {}
    for position, run_id, status, error, final, first, effort, mode in rows:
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
        out[position] = (run_id, score)
    return out
