"""Data access for tunings (keyword-only arguments): the tuning rows, their evaluations, the runs of those,
and the scores of the runs as the store holds them."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import and_, func, select, update
from sqlalchemy.orm import Session

from ..errors import NotFound
from ..models import Run, RunStatus, Trial, Tuning, TuningEvaluation, TuningRun, TuningStatus
from ..repository import ACTIVE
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


def _now() -> datetime:
    return datetime.now(UTC)


def create_tuning(session: Session, *, name: str, request: dict[str, Any], study: str, total: int) -> Tuning:
    """A new running tuning with no evaluations yet (committed)."""
    tuning = Tuning(
        name=name, status=TuningStatus.running, created_at=_now(), request=request, study=study, total=total, asked=0
    )
    session.add(tuning)
    session.commit()
    return tuning


def get_tuning(session: Session, *, tuning_id: int) -> Tuning:
    """The tuning, or NotFound."""
    tuning = session.get(Tuning, tuning_id, populate_existing=True)
    if tuning is None:
        raise NotFound(f"tuning {tuning_id} not found")
    return tuning


def list_tunings(session: Session, *, limit: int, offset: int) -> tuple[list[Tuning], int]:
    """A page of tunings, newest first, and how many there are."""
    count = session.scalar(select(func.count()).select_from(Tuning)) or 0
    rows = session.scalars(select(Tuning).order_by(Tuning.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), count


def running_tunings(session: Session) -> list[int]:
    """Ids of the running tunings, oldest first."""
    return list(session.scalars(select(Tuning.id).where(Tuning.status == TuningStatus.running).order_by(Tuning.id)))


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


def _runs_of(tuning_id: int) -> Any:
    return select(TuningRun.run_id).where(TuningRun.tuning_id == tuning_id)


def active_runs(session: Session, *, tuning_id: int) -> list[int]:
    """Ids of the tuning's runs that are queued or running."""
    return list(session.scalars(select(Run.id).where(Run.id.in_(_runs_of(tuning_id)), Run.status.in_(ACTIVE))))


def finish_tuning(session: Session, *, tuning_id: int, status: TuningStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    result = session.execute(
        update(Tuning)
        .where(Tuning.id == tuning_id, Tuning.status == TuningStatus.running)
        .values(status=status, finished_at=_now())
    )
    session.commit()
    return bool(getattr(result, "rowcount", 0) == 1)


def delete_tuning(session: Session, *, tuning: Tuning, keep_runs: bool) -> None:
    """Delete the tuning with its evaluations, and its runs unless `keep_runs` (committed)."""
    if not keep_runs:
        for run in session.scalars(select(Run).where(Run.id.in_(_runs_of(tuning.id)))).all():
            session.delete(run)
    session.delete(tuning)
    session.commit()


def run_scores(session: Session, *, tuning_id: int, target: float) -> dict[tuple[int, int], tuple[int, Score]]:
    """{(number, condition): (run_id, Score)} of the tuning's runs that exist (a deleted run has none);
    trials_to_target as `studies.store.run_scores` computes it, in one aggregate query."""
    rows = session.execute(
        select(
            TuningRun.number,
            TuningRun.condition,
            Run.id,
            Run.status,
            Run.error,
            Run.final_mse,
            Run.first_mse,
            Run.mean_effort,
            Run.slowest_mode,
        )
        .join(Run, Run.id == TuningRun.run_id)
        .where(TuningRun.tuning_id == tuning_id)
    ).all()
    reached = dict(
        session.execute(
            select(Trial.run_id, func.min(Trial.trial))
            .join(TuningRun, and_(TuningRun.run_id == Trial.run_id, TuningRun.tuning_id == tuning_id))
            .join(Run, Run.id == Trial.run_id)
            .where(Run.status == RunStatus.done, Trial.mse <= target * Run.first_mse)
            .group_by(Trial.run_id)
        ).all()
    )
    out: dict[tuple[int, int], tuple[int, Score]] = {}
    for number, condition, run_id, status, error, final, first, effort, mode in rows:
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
        out[number, condition] = (run_id, score)
    return out
