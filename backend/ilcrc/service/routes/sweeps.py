"""/api/sweeps: submit, list, read, cancel and delete sweeps, the studies whose points are drawn when they are
submitted, on a grid or at random (`studies.driver` runs each point as normal runs)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Response, status

from .. import repository as repo
from ..deps import MAX_ID, SessionDep, SettingsDep, WriteSessionDep
from ..models import StudyKind
from ..schemas import SweepCreate, SweepPublic, SweepsPublic
from ..studies.scores import check_budget
from ..studies.space import StudyError, check_space, points
from ..studies.views import sweep_view
from ..validation import validated_spec
from .studies import DriverDep, Limit, Offset, cancel_study, delete_study, invalid

__all__ = ["router"]

router = APIRouter(prefix="/sweeps", tags=["sweeps"])

SweepId = Annotated[int, Path(ge=0, le=MAX_ID, description="a sweep's id")]
KIND = StudyKind.sweep


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def submit_sweep(body: SweepCreate, session: WriteSessionDep, driver: DriverDep) -> SweepPublic:
    """Check the budget, every value of every field and every condition (422 naming it), store the sweep
    and start feeding its points; never refused by the active-run limit (points wait for room)."""
    parsed = validated_spec(body.spec)
    conditions = body.conditions or [{}]
    try:
        check_budget(body.budget)
        chosen = points(
            body.grid,
            sampling=body.sampling,
            seed=body.seed,
            max_points=body.max_points,
            conditions=len(conditions),
            field="grid",
        )
        check_space(body.spec, body.grid, conditions, field="grid")
    except StudyError as exc:
        raise invalid(exc) from None
    request = body.model_dump(mode="json", exclude={"name"}) | {"scheme": parsed.scheme.model_dump()}
    name = body.name or f"sweep {parsed.scheme.key} {' x '.join(body.grid)}"
    study = repo.create_study(
        session, kind=KIND, sampler=body.sampling, name=name, request=request, total=len(chosen), points=chosen
    )
    driver.created()
    return sweep_view(session, study, with_points=False)


@router.get("")
def list_sweeps(session: SessionDep, settings: SettingsDep, limit: Limit = 50, offset: Offset = 0) -> SweepsPublic:
    """Sweeps, newest first, with their progress (no points)."""
    rows, count = repo.list_studies(session, kind=KIND, limit=min(limit, settings.max_page_size), offset=offset)
    return SweepsPublic(data=[sweep_view(session, study, with_points=False) for study in rows], count=count)


@router.get("/{sweep_id}")
def read_sweep(sweep_id: SweepId, session: SessionDep) -> SweepPublic:
    """The sweep with every point's params, status and scores, and the best point."""
    return sweep_view(session, repo.get_study(session, kind=KIND, number=sweep_id), with_points=True)


@router.post("/{sweep_id}/cancel")
def cancel_sweep(sweep_id: SweepId, session: SessionDep, driver: DriverDep) -> SweepPublic:
    """Stop feeding and cancel the queued and running points; 409 if the sweep has finished."""
    study = cancel_study(session, driver, kind=KIND, number=sweep_id)
    return sweep_view(session, study, with_points=False)


@router.delete("/{sweep_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_sweep(sweep_id: SweepId, session: SessionDep, driver: DriverDep, keep_runs: bool = False) -> Response:
    """Cancel the sweep if it is running, then delete it with its runs (`keep_runs=true`: the runs stay,
    as ordinary runs with the sweep's tag)."""
    return delete_study(session, driver, kind=KIND, number=sweep_id, keep_runs=keep_runs)
