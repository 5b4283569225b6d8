"""/api/sweeps: submit, list, read, cancel and delete sweeps (a sweep's points are normal runs)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Path, Response, status
from fastapi.exceptions import RequestValidationError
from sqlalchemy.orm import Session

from ..deps import MAX_ID, SessionDep, SettingsDep, WriteSessionDep
from ..models import Sweep, SweepStatus
from ..schemas import SweepCreate, SweepPoint, SweepPublic, SweepRunScore, SweepsPublic
from ..studies import store
from ..studies.feeder import SweepFeeder
from ..studies.scores import FINAL, Score, best, worst_case
from ..studies.space import SpaceError, check_space, points
from ..validation import validated_spec
from .studies import Limit, Offset, app_state, cancel_study, delete_study, metrics, study_fields

__all__ = ["router"]

router = APIRouter(prefix="/sweeps", tags=["sweeps"])

SweepId = Annotated[int, Path(ge=0, le=MAX_ID, description="a sweep's id")]


FeederDep = Annotated[SweepFeeder, Depends(app_state("sweeps"))]


def _view(session: Session, sweep: Sweep, *, with_points: bool) -> SweepPublic:
    """The sweep with its progress in points, and (`with_points`) every point and the best one."""
    request = sweep.request
    conditions = len(request["conditions"]) or 1
    scored = store.run_scores(session, sweep=sweep, target=request["target"])
    unfed = Score("pending" if sweep.status == SweepStatus.running else "cancelled")
    views, scores = [], []
    for index, params in enumerate(sweep.points):
        runs = []
        for condition in range(conditions):
            position = index * conditions + condition
            missing = Score("deleted") if position < sweep.fed else unfed
            run_id, score = scored.get(position, (None, missing))
            runs.append((condition, run_id, score))
        score = worst_case([s for _, _, s in runs])
        views.append(_point(index, params, score, runs))
        scores.append(score)
    view = SweepPublic(
        **study_fields(sweep, fields=list(request["grid"])),
        progress={"done": sum(s.status in FINAL for s in scores), "total": len(scores), "runs": sweep.total},
    )
    if with_points:
        chosen = best(scores, objective=request["objective"], budget=request["budget"])
        view.points = views
        view.best = None if chosen is None else views[chosen]
    return view


def _point(index: int, params: dict[str, Any], score: Score, runs: list[tuple[int, int | None, Score]]) -> SweepPoint:
    return SweepPoint(
        index=index,
        params=params,
        run_id=runs[0][1],
        stable=score.stable,
        diverged=score.diverged,
        runs=[SweepRunScore(condition=c, run_id=run_id, **metrics(s)) for c, run_id, s in runs],
        **metrics(score),
    )


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def submit_sweep(body: SweepCreate, session: WriteSessionDep, feeder: FeederDep) -> SweepPublic:
    """Check every value of every field and every condition (422 naming it), store the sweep and start
    feeding its points; never refused by the active-run limit (points wait for room)."""
    parsed = validated_spec(body.spec)
    conditions = body.conditions or [{}]
    try:
        chosen = points(
            body.grid, sampling=body.sampling, seed=body.seed, max_points=body.max_points, conditions=len(conditions)
        )
        check_space(body.spec, body.grid, conditions)
    except SpaceError as exc:
        raise RequestValidationError([{"loc": ["body", *exc.loc], "msg": exc.message, "type": "SpaceError"}]) from None
    request = body.model_dump(mode="json", exclude={"name"}) | {"scheme": parsed.scheme.model_dump()}
    name = body.name or f"sweep {parsed.scheme.key} {' x '.join(body.grid)}"
    total = len(chosen) * len(conditions)
    sweep = store.create_sweep(session, name=name, request=request, points=chosen, total=total)
    feeder.created()
    return _view(session, sweep, with_points=False)


@router.get("")
def list_sweeps(
    session: SessionDep,
    settings: SettingsDep,
    limit: Limit = 50,
    offset: Offset = 0,
) -> SweepsPublic:
    """Sweeps, newest first, with their progress (no points)."""
    rows, count = store.list_sweeps(session, limit=min(limit, settings.max_page_size), offset=offset)
    return SweepsPublic(data=[_view(session, sweep, with_points=False) for sweep in rows], count=count)


@router.get("/{sweep_id}")
def read_sweep(sweep_id: SweepId, session: SessionDep) -> SweepPublic:
    """The sweep with every point's params, status and scores, and the best point."""
    return _view(session, store.get_sweep(session, sweep_id=sweep_id), with_points=True)


@router.post("/{sweep_id}/cancel")
def cancel_sweep(sweep_id: SweepId, session: SessionDep, feeder: FeederDep) -> SweepPublic:
    """Stop feeding and cancel the queued and running points; 409 if the sweep has finished."""
    return _view(session, cancel_study(session, feeder, Sweep, sweep_id), with_points=False)


@router.delete("/{sweep_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_sweep(sweep_id: SweepId, session: SessionDep, feeder: FeederDep, keep_runs: bool = False) -> Response:
    """Cancel the sweep if it is running, then delete it with its runs (`keep_runs=true`: the runs stay,
    as ordinary runs with the sweep's tag)."""
    return delete_study(session, feeder, Sweep, sweep_id, keep_runs=keep_runs)
