"""/api/tunings: submit, list, read, cancel and delete tunings, the studies whose points are asked one at a
time from Optuna's TPE sampler (`studies.driver` runs each point, an evaluation, as one run per condition)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Response, status
from sqlalchemy.orm import Session

from .. import repository as repo
from ..deps import MAX_ID, SessionDep, SettingsDep, WriteSessionDep
from ..models import Sampler, Study, StudyKind
from ..schemas import TuningCreate, TuningPublic, TuningsPublic
from ..studies import tpe
from ..studies.driver import StudyDriver
from ..studies.scores import check_budget
from ..studies.space import MAX_RUNS, StudyError, check_space
from ..studies.views import tuning_view
from ..validation import validated_spec
from .studies import DriverDep, Limit, Offset, cancel_study, delete_study, invalid

__all__ = ["router"]

router = APIRouter(prefix="/tunings", tags=["tunings"])

TuningId = Annotated[int, Path(ge=0, le=MAX_ID, description="a tuning's id")]
KIND = StudyKind.tuning


def _check(body: TuningCreate, conditions: int) -> None:
    """StudyError naming the field of a tuning that cannot be run as asked."""
    if body.evaluations * conditions > MAX_RUNS:
        message = f"{body.evaluations} evaluations x {conditions} conditions is more than {MAX_RUNS} runs"
        raise StudyError(("evaluations",), message)
    if body.scored_on is not None and body.scored_on >= conditions:
        raise StudyError(("scored_on",), f"there are {conditions} conditions: give 0 to {conditions - 1}")
    check_budget(body.budget)


def _view(session: Session, study: Study, driver: StudyDriver, *, with_evaluations: bool) -> TuningPublic:
    parallel = driver.parallel(len(study.request["conditions"]))
    return tuning_view(session, study, parallel=parallel, with_evaluations=with_evaluations)


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def submit_tuning(body: TuningCreate, session: WriteSessionDep, driver: DriverDep) -> TuningPublic:
    """Check the evaluations, the budget, the space's ranges and values and every condition (422 naming the
    field), store the tuning and start it."""
    parsed = validated_spec(body.spec)
    conditions = body.conditions or [{}]
    try:
        _check(body, len(conditions))
        check_space(body.spec, body.space, conditions, field="space")
    except StudyError as exc:
        raise invalid(exc) from None
    request = body.model_dump(mode="json", exclude={"name"}, exclude_none=False) | {
        "scheme": parsed.scheme.model_dump(),
        "trials": parsed.trials,
    }
    name = body.name or f"tuning {parsed.scheme.key} {' x '.join(body.space)}"
    study = repo.create_study(
        session,
        kind=KIND,
        sampler=Sampler.tpe,
        name=name,
        request=request,
        total=body.evaluations,
        points=[],
        optuna_study=tpe.study_name(),
    )
    driver.created()
    return _view(session, study, driver, with_evaluations=False)


@router.get("")
def list_tunings(
    session: SessionDep, settings: SettingsDep, driver: DriverDep, limit: Limit = 50, offset: Offset = 0
) -> TuningsPublic:
    """Tunings, newest first, with their progress (no evaluations)."""
    rows, count = repo.list_studies(session, kind=KIND, limit=min(limit, settings.max_page_size), offset=offset)
    return TuningsPublic(data=[_view(session, study, driver, with_evaluations=False) for study in rows], count=count)


@router.get("/{tuning_id}")
def read_tuning(tuning_id: TuningId, session: SessionDep, driver: DriverDep) -> TuningPublic:
    """The tuning with every evaluation's params, runs, metrics and value, the best so far and the best."""
    study = repo.get_study(session, kind=KIND, number=tuning_id)
    return _view(session, study, driver, with_evaluations=True)


@router.post("/{tuning_id}/cancel")
def cancel_tuning(tuning_id: TuningId, session: SessionDep, driver: DriverDep) -> TuningPublic:
    """Stop asking, cancel the queued and running runs and fail their evaluations; 409 if finished."""
    study = cancel_study(session, driver, kind=KIND, number=tuning_id)
    return _view(session, study, driver, with_evaluations=False)


@router.delete("/{tuning_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_tuning(tuning_id: TuningId, session: SessionDep, driver: DriverDep, keep_runs: bool = False) -> Response:
    """Cancel the tuning if it is running, then delete it and its runs (`keep_runs=true`: the runs stay, as
    ordinary runs with the tuning's tag)."""
    return delete_study(session, driver, kind=KIND, number=tuning_id, keep_runs=keep_runs)
