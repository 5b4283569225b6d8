"""Data access a sweep and a tuning share (keyword-only arguments): the study row, and the runs a link
table (`SweepRun`, `TuningRun`) ties to it with the scores of those runs as the store holds them.

A link table is named by its class and `of_study`, the clause picking one study's rows of it."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime
from typing import Any, TypeVar

from sqlalchemy import ColumnElement, and_, func, select, update
from sqlalchemy.orm import InstrumentedAttribute, Session

from ..errors import NotFound
from ..models import Run, RunStatus, StudyStatus, Sweep, SweepRun, Trial, Tuning, TuningRun
from ..repository import ACTIVE
from .scores import Score

__all__ = [
    "active_runs",
    "add_study",
    "count_active",
    "delete_study",
    "finish_study",
    "get_study",
    "list_studies",
    "now",
    "run_scores",
    "running_studies",
]

StudyT = TypeVar("StudyT", Sweep, Tuning)
Link = type[SweepRun] | type[TuningRun]


def now() -> datetime:
    """The time a study is created or finished at."""
    return datetime.now(UTC)


def add_study(session: Session, study: StudyT) -> StudyT:
    """Store `study` as running, created now (committed)."""
    study.status, study.created_at = StudyStatus.running, now()
    session.add(study)
    session.commit()
    return study


def get_study(session: Session, model: type[StudyT], *, study_id: int) -> StudyT:
    """The study (`Sweep` or `Tuning`) read afresh, or NotFound."""
    study = session.get(model, study_id, populate_existing=True)
    if study is None:
        raise NotFound(f"{model.__name__.lower()} {study_id} not found")
    return study


def list_studies(session: Session, model: type[StudyT], *, limit: int, offset: int) -> tuple[list[StudyT], int]:
    """A page of studies, newest first, and how many there are."""
    count = session.scalar(select(func.count()).select_from(model)) or 0
    rows = session.scalars(select(model).order_by(model.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), count


def running_studies(session: Session, model: type[Sweep] | type[Tuning]) -> list[int]:
    """Ids of the running studies, oldest first."""
    return list(session.scalars(select(model.id).where(model.status == StudyStatus.running).order_by(model.id)))


def finish_study(session: Session, model: type[Sweep] | type[Tuning], *, study_id: int, status: StudyStatus) -> bool:
    """running -> `status` (committed); whether it was running."""
    result = session.execute(
        update(model)
        .where(model.id == study_id, model.status == StudyStatus.running)
        .values(status=status, finished_at=now())
    )
    session.commit()
    return bool(getattr(result, "rowcount", 0) == 1)


def _runs_of(link: Link, of_study: ColumnElement[bool]) -> Any:
    return select(link.run_id).where(of_study)


def active_runs(session: Session, link: Link, *, of_study: ColumnElement[bool]) -> list[int]:
    """Ids of the study's runs that are queued or running."""
    return list(session.scalars(select(Run.id).where(Run.id.in_(_runs_of(link, of_study)), Run.status.in_(ACTIVE))))


def count_active(session: Session, link: Link, *, of_study: ColumnElement[bool]) -> int:
    """The study's runs that are queued or running."""
    query = select(func.count()).select_from(Run).where(Run.id.in_(_runs_of(link, of_study)), Run.status.in_(ACTIVE))
    return session.scalar(query) or 0


def delete_study(
    session: Session, study: Sweep | Tuning, link: Link, *, of_study: ColumnElement[bool], keep_runs: bool
) -> None:
    """Delete the study (its link rows go with it), and its runs unless `keep_runs` (committed)."""
    if not keep_runs:
        for run in session.scalars(select(Run).where(Run.id.in_(_runs_of(link, of_study)))).all():
            session.delete(run)
    session.delete(study)
    session.commit()


def run_scores(
    session: Session,
    link: Link,
    *,
    of_study: ColumnElement[bool],
    keys: Sequence[InstrumentedAttribute[int]],
    target: float,
) -> dict[tuple[int, ...], tuple[int, Score]]:
    """{the link's `keys`: (run_id, Score)} of the study's runs that exist (a deleted run has no entry).

    trials_to_target is one aggregate query over the stored per-trial MSE (the first trial at or below
    `target` x the first trial's), so reading a study costs two queries whatever its size."""
    rows = session.execute(
        select(
            Run.id,
            Run.status,
            Run.error,
            Run.final_mse,
            Run.first_mse,
            Run.mean_effort,
            Run.slowest_mode,
            *keys,
        )
        .join(Run, Run.id == link.run_id)
        .where(of_study)
    ).all()
    reached = dict(
        session.execute(
            select(Trial.run_id, func.min(Trial.trial))
            .join(link, and_(link.run_id == Trial.run_id, of_study))
            .join(Run, Run.id == Trial.run_id)
            .where(Run.status == RunStatus.done, Trial.mse <= target * Run.first_mse)
            .group_by(Trial.run_id)
        ).all()
    )
    out: dict[tuple[int, ...], tuple[int, Score]] = {}
    for row in rows:
        run_id, status, error, final, first, effort, mode, *key = tuple[Any, ...](row)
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
        out[tuple(key)] = (run_id, score)
    return out
