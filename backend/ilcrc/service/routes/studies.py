"""What /api/sweeps and /api/tunings do alike: a page's query, a score's metrics, cancel and delete through
the study's driver (`studies.driver`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated, Any

from fastapi import Query, Request, Response, status
from sqlalchemy.orm import Session

from ..deps import MAX_INT
from ..errors import Conflict
from ..models import Sweep, Tuning
from ..studies import study_store
from ..studies.driver import StudyDriver
from ..studies.scores import Score
from ..studies.study_store import StudyT

__all__ = ["Limit", "Offset", "app_state", "cancel_study", "delete_study", "metrics", "study_fields"]

Limit = Annotated[int, Query(ge=1, le=MAX_INT)]
Offset = Annotated[int, Query(ge=0, le=MAX_INT)]


def app_state(name: str) -> Callable[[Request], Any]:
    """A dependency: what the app keeps as `app.state.<name>` (a study's driver)."""

    def get(request: Request) -> Any:
        return getattr(request.app.state, name)

    return get


def study_fields(study: Sweep | Tuning, *, fields: list[str]) -> dict[str, Any]:
    """The fields of `schemas.StudyPublic` but `progress`: who, when, the fields studied and the request."""
    return {
        "id": study.id,
        "name": study.name,
        "tags": study.request["tags"],
        "status": study.status,
        "created_at": study.created_at,
        "finished_at": study.finished_at,
        "fields": fields,
        "request": study.request,
    }


def metrics(score: Score) -> dict[str, Any]:
    """A score as a run's or a point's view shows it."""
    return {
        "status": score.status,
        "first_mse": score.first_mse,
        "final_mse": score.final_mse,
        "trials_to_target": score.trials_to_target,
        "mean_effort": score.mean_effort,
        "slowest_mode": score.slowest_mode,
        "error": score.error,
    }


def cancel_study(session: Session, driver: StudyDriver, model: type[StudyT], study_id: int) -> StudyT:
    """Cancel the study (404 if there is none, 409 if it has finished); the study as the cancel left it."""
    study_store.get_study(session, model, study_id=study_id)
    session.rollback()  # no snapshot held open while the driver writes
    if not driver.cancel(study_id):
        finished = study_store.get_study(session, model, study_id=study_id).status
        raise Conflict(f"{model.__name__.lower()} {study_id} has already finished ({finished})")
    session.rollback()  # a new snapshot: the cancel happened in another session
    return study_store.get_study(session, model, study_id=study_id)


def delete_study(
    session: Session, driver: StudyDriver, model: type[StudyT], study_id: int, *, keep_runs: bool
) -> Response:
    """Delete the study through its driver (404 if there is none), and its runs unless `keep_runs`."""
    study_store.get_study(session, model, study_id=study_id)
    session.rollback()  # no snapshot held open while the driver writes
    driver.delete(study_id, keep_runs=keep_runs)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
