"""Data access for tunings (keyword-only arguments): the tuning rows, their evaluations, the runs of those,
and the scores of the runs as the store holds them."""

from __future__ import annotations

from typing import Any

from sqlalchemy import ColumnElement, select
from sqlalchemy.orm import Session

from ..models import Run, Tuning, TuningEvaluation, TuningRun, TuningStatus
from . import study_store
from .scores import Score

__all__ = [
    "active_runs",
    "add_evaluation",
    "create_tuning",
    "delete_tuning",
    "evaluations",
    "finish_tuning",
    "get_tuning",
    "link_run",
    "list_tunings",
    "run_scores",
    "running_tunings",
]


def create_tuning(session: Session, *, name: str, request: dict[str, Any], study: str, total: int) -> Tuning:
    """A new running tuning with no evaluations yet (committed)."""
    tuning = Tuning(name=name, request=request, study=study, total=total, asked=0)
    return study_store.add_study(session, tuning)


def get_tuning(session: Session, *, tuning_id: int) -> Tuning:
    """The tuning, or NotFound."""
    return study_store.get_study(session, Tuning, study_id=tuning_id)


def list_tunings(session: Session, *, limit: int, offset: int) -> tuple[list[Tuning], int]:
    """A page of tunings, newest first, and how many there are."""
    return study_store.list_studies(session, Tuning, limit=limit, offset=offset)


def running_tunings(session: Session) -> list[int]:
    """Ids of the running tunings, oldest first."""
    return study_store.running_studies(session, Tuning)


def add_evaluation(session: Session, *, tuning: Tuning, trial: int, params: dict[str, Any]) -> TuningEvaluation:
    """The tuning's next evaluation, of Optuna's trial `trial`, counted asked (not committed)."""
    evaluation = TuningEvaluation(tuning_id=tuning.id, number=tuning.asked, trial=trial, params=params)
    session.add(evaluation)
    tuning.asked += 1
    return evaluation


def link_run(session: Session, *, evaluation: TuningEvaluation, condition: int, run: Run) -> None:
    """Make `run` the evaluation's run under `condition` (not committed)."""
    session.add(TuningRun(tuning_id=evaluation.tuning_id, number=evaluation.number, condition=condition, run_id=run.id))


def evaluations(session: Session, *, tuning_id: int, told: bool | None = None) -> list[TuningEvaluation]:
    """The tuning's evaluations in order of number (`told`: only those told, or only those not yet)."""
    query = select(TuningEvaluation).where(TuningEvaluation.tuning_id == tuning_id)
    if told is not None:
        query = query.where(TuningEvaluation.state.is_not(None) if told else TuningEvaluation.state.is_(None))
    return list(session.scalars(query.order_by(TuningEvaluation.number)))


def _of(tuning_id: int) -> ColumnElement[bool]:
    return TuningRun.tuning_id == tuning_id


def active_runs(session: Session, *, tuning_id: int) -> list[int]:
    """Ids of the tuning's runs that are queued or running."""
    return study_store.active_runs(session, TuningRun, of_study=_of(tuning_id))


def finish_tuning(session: Session, *, tuning_id: int, status: TuningStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    return study_store.finish_study(session, Tuning, study_id=tuning_id, status=status)


def delete_tuning(session: Session, *, tuning: Tuning, keep_runs: bool) -> None:
    """Delete the tuning with its evaluations, and its runs unless `keep_runs` (committed)."""
    study_store.delete_study(session, tuning, TuningRun, of_study=_of(tuning.id), keep_runs=keep_runs)


def run_scores(session: Session, *, tuning_id: int, target: float) -> dict[tuple[int, int], tuple[int, Score]]:
    """{(number, condition): (run_id, Score)} of the tuning's runs that exist (a deleted run has none); see
    `study_store.run_scores`."""
    scored = study_store.run_scores(
        session, TuningRun, of_study=_of(tuning_id), keys=(TuningRun.number, TuningRun.condition), target=target
    )
    return {(number, condition): value for (number, condition), value in scored.items()}
