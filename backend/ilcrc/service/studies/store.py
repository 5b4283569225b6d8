"""Data access for sweeps (keyword-only arguments): the sweep rows, the runs of their points, and the
scores of those runs as the store holds them."""

from __future__ import annotations

from typing import Any

from sqlalchemy import ColumnElement
from sqlalchemy.orm import Session

from ..models import Run, Sweep, SweepRun, SweepStatus
from . import study_store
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


def create_sweep(
    session: Session, *, name: str, request: dict[str, Any], points: list[dict[str, Any]], total: int
) -> Sweep:
    """A new running sweep with no runs yet (committed)."""
    sweep = Sweep(name=name, request=request, points=points, total=total, fed=0)
    return study_store.add_study(session, sweep)


def get_sweep(session: Session, *, sweep_id: int) -> Sweep:
    """The sweep, or NotFound."""
    return study_store.get_study(session, Sweep, study_id=sweep_id)


def list_sweeps(session: Session, *, limit: int, offset: int) -> tuple[list[Sweep], int]:
    """A page of sweeps, newest first, and how many there are."""
    return study_store.list_studies(session, Sweep, limit=limit, offset=offset)


def running_sweeps(session: Session) -> list[int]:
    """Ids of the sweeps still feeding or waiting for their runs, oldest first."""
    return study_store.running_studies(session, Sweep)


def link_run(session: Session, *, sweep: Sweep, run: Run) -> None:
    """Make `run` the sweep's run at position `sweep.fed`, and count it fed (not committed)."""
    session.add(SweepRun(sweep_id=sweep.id, position=sweep.fed, run_id=run.id))
    sweep.fed += 1


def _of(sweep_id: int) -> ColumnElement[bool]:
    return SweepRun.sweep_id == sweep_id


def count_active(session: Session, *, sweep_id: int) -> int:
    """The sweep's runs that are queued or running."""
    return study_store.count_active(session, SweepRun, of_study=_of(sweep_id))


def active_runs(session: Session, *, sweep_id: int) -> list[int]:
    """Ids of the sweep's runs that are queued or running."""
    return study_store.active_runs(session, SweepRun, of_study=_of(sweep_id))


def finish_sweep(session: Session, *, sweep_id: int, status: SweepStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    return study_store.finish_study(session, Sweep, study_id=sweep_id, status=status)


def delete_sweep(session: Session, *, sweep: Sweep, keep_runs: bool) -> None:
    """Delete the sweep, and its runs unless `keep_runs` (committed)."""
    study_store.delete_study(session, sweep, SweepRun, of_study=_of(sweep.id), keep_runs=keep_runs)


def run_scores(session: Session, *, sweep: Sweep, target: float) -> dict[int, tuple[int, Score]]:
    """{position: (run_id, Score)} of the sweep's runs that exist (a deleted run has no entry); see
    `study_store.run_scores`."""
    scored = study_store.run_scores(session, SweepRun, of_study=_of(sweep.id), keys=(SweepRun.position,), target=target)
    return {position: value for (position,), value in scored.items()}
