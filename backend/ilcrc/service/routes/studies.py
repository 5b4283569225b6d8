"""What /api/sweeps and /api/tunings do alike: a page's query, the driver of the studies, a study's 422, and
cancel and delete through the driver (`studies.driver`)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Query, Request, Response, status
from fastapi.exceptions import RequestValidationError
from sqlalchemy.orm import Session

from .. import repository as repo
from ..deps import MAX_INT
from ..errors import Conflict
from ..models import Study
from ..studies.driver import StudyDriver
from ..studies.space import StudyError

__all__ = ["DriverDep", "Limit", "Offset", "cancel_study", "delete_study", "invalid"]

Limit = Annotated[int, Query(ge=1, le=MAX_INT)]
Offset = Annotated[int, Query(ge=0, le=MAX_INT)]


async def get_driver(request: Request) -> StudyDriver:
    driver: StudyDriver = request.app.state.studies
    return driver


DriverDep = Annotated[StudyDriver, Depends(get_driver)]


def invalid(exc: StudyError) -> RequestValidationError:
    """The 422 of a study request that cannot be, naming its field."""
    return RequestValidationError([{"loc": ["body", *exc.loc], "msg": exc.message, "type": "value_error"}])


def cancel_study(session: Session, driver: StudyDriver, *, kind: str, number: int) -> Study:
    """Cancel the study (404 if there is none, 409 if it has finished); the study as the cancel left it."""
    study_id = repo.get_study(session, kind=kind, number=number).id
    session.rollback()  # no snapshot held open while the driver writes
    if not driver.cancel(study_id):
        finished = repo.study_by_id(session, study_id=study_id).status
        raise Conflict(f"{kind} {number} has already finished ({finished})")
    session.rollback()  # a new snapshot: the cancel happened in another session
    return repo.study_by_id(session, study_id=study_id)


def delete_study(session: Session, driver: StudyDriver, *, kind: str, number: int, keep_runs: bool) -> Response:
    """Delete the study through the driver (404 if there is none), and its runs unless `keep_runs`."""
    study_id = repo.get_study(session, kind=kind, number=number).id
    session.rollback()  # no snapshot held open while the driver writes
    driver.delete(study_id, keep_runs=keep_runs)
    return Response(status_code=status.HTTP_204_NO_CONTENT)
