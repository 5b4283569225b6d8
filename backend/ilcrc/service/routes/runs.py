"""/api/runs: submit, list, read, label, cancel, delete and clone runs."""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Query, Response, status
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel
from sqlalchemy.orm import Session

from ilcrc.engine import SPEC_VERSION, RunProblem

from ...version import __version__
from .. import repository as repo
from ..deps import MAX_ID, MAX_INT, FinishedReadsDep, JobsDep, RunId, SessionDep, SettingsDep, WriteSessionDep
from ..errors import Conflict, TooBusy
from ..models import Run, RunKind, RunStatus
from ..runner import JobManager
from ..schemas import Origin, RunClone, RunCreate, RunFacets, RunPublic, RunSet, RunsPublic, RunUpdate, SortKey
from ..settings import Settings
from ..validation import merged, prepared

__all__ = ["public", "router", "run_filter"]

router = APIRouter(prefix="/runs", tags=["runs"])


def public(run: Run, jobs: JobManager) -> RunPublic:
    """The run as the API shows it, with live progress."""
    summary = None
    if run.status == RunStatus.done:
        summary = {
            "first_mse": run.first_mse,
            "final_mse": run.final_mse,
            "min_mse": run.min_mse,
            "mean_effort": run.mean_effort,
            "saturated_fraction": run.saturated_fraction,
        }
    view: dict[str, Any] = {
        "id": run.id,
        "name": run.name,
        "tags": run.tags,
        "notes": run.notes,
        "status": run.status,
        "created_at": run.created_at,
        "started_at": run.started_at,
        "finished_at": run.finished_at,
        "scheme": (
            {"mode": run.mode, "models": run.models, "error_path": run.error_path}
            if run.family == "internal-model"
            else {"family": run.family, "mode": run.mode}
        ),
        "condition": run.condition,
        "spec": run.spec,
        "engine_version": run.engine_version,
        "error": run.error,
        "progress": jobs.progress_of(run),
        "summary": summary,
        "kind": run.kind,
        "design_run_id": run.design_run_id,
        "measurement": run.measurement,
    }
    return RunPublic.model_validate(view)


def _submit(
    session: Session,
    jobs: JobManager,
    settings: Settings,
    *,
    problem: RunProblem,
    name: str | None,
    tags: list[str],
    notes: str,
) -> RunPublic:
    if repo.room_for_runs(session, limit=settings.max_active_runs) <= 0:  # the room is held until the commit
        raise TooBusy(f"{settings.max_active_runs} runs are queued or running already; try again later")
    parsed = problem.spec
    run = repo.create_run(
        session,
        spec=parsed.given(),
        spec_version=SPEC_VERSION,
        scheme=parsed.scheme.model_dump(),
        trials=parsed.trials,
        engine_version=__version__,
        name=name or parsed.scheme.key,
        tags=tags,
        notes=notes,
    )
    jobs.submit(run, problem)
    return public(run, jobs)


@router.post("", status_code=status.HTTP_202_ACCEPTED)
def submit_run(body: RunCreate, session: WriteSessionDep, jobs: JobsDep, settings: SettingsDep) -> RunPublic:
    """Validate the spec and queue a run: the spec is stored as validated (`RunSpec.given`), and the problem
    goes to the worker as it was checked here."""
    problem = prepared(body.spec)
    return _submit(session, jobs, settings, problem=problem, name=body.name, tags=body.tags, notes=body.notes)


def _json(view: BaseModel) -> Response:
    """`view` encoded by pydantic at once: returned as a Response, FastAPI neither validates it again nor
    takes a second trip through the thread pool for that (the cost of a read under many readers)."""
    return Response(view.model_dump_json(), media_type="application/json")


MAX_IDS = 500
"""Most runs one `ids` list names (a bookmark of a comparison; the dashboard asks in pages of this)."""


def run_filter(
    ids: Annotated[
        str | None, Query(pattern=r"^\d{1,10}(,\d{1,10})*$", max_length=5500, description="only these runs: 2,3,7")
    ] = None,
    q: Annotated[
        str | None, Query(max_length=200, description="words in the name, a tag or the notes; #N: run N")
    ] = None,
    status: Annotated[RunStatus | None, Query()] = None,
    kind: Annotated[RunKind | None, Query(description="simulated, or measured: trials from a rig")] = None,
    family: Annotated[str | None, Query(pattern="^[a-z0-9-]{1,40}$")] = None,
    mode: Annotated[str | None, Query(pattern="^(ilc|rc)$")] = None,
    models: Annotated[int | None, Query(ge=1, le=2)] = None,
    error_path: Annotated[str | None, Query(pattern="^(current|previous)$")] = None,
    tag: Annotated[str | None, Query(max_length=100)] = None,
    condition: Annotated[
        str | None, Query(max_length=300, description="the label, as GET /api/runs/facets lists it")
    ] = None,
    origin: Annotated[
        Origin | None, Query(description="single: launched on its own; sweep, tuning, study: made by one")
    ] = None,
    since: Annotated[datetime | None, Query(description="created at or after (UTC unless the time says)")] = None,
    until: Annotated[datetime | None, Query(description="created at or before")] = None,
    final_mse_min: Annotated[float | None, Query(ge=0)] = None,
    final_mse_max: Annotated[float | None, Query(ge=0)] = None,
) -> repo.RunFilter:
    """The filters of a list of runs, from the query string (every given one at once)."""
    wanted = None if ids is None else [int(i) for i in ids.split(",")]
    refusal = None
    if wanted is not None and len(wanted) > MAX_IDS:
        refusal = f"at most {MAX_IDS} ids at a time, not {len(wanted)}"
    elif wanted is not None and max(wanted) > MAX_ID:  # a 32-bit column: PostgreSQL would refuse the query
        refusal = f"an id is at most {MAX_ID}, not {max(wanted)}"
    if refusal is not None:
        raise RequestValidationError([{"loc": ["query", "ids"], "msg": refusal, "type": "value_error"}])
    return repo.RunFilter(
        ids=wanted,
        q=q,
        status=status,
        kind=kind,
        family=family,
        mode=mode,
        models=models,
        error_path=error_path,
        tag=tag,
        condition=condition,
        origin=origin,
        since=_utc(since),
        until=_utc(until),
        final_mse_min=final_mse_min,
        final_mse_max=final_mse_max,
    )


def _utc(moment: datetime | None) -> datetime | None:
    """The time in UTC (the store's; one without a zone is read as UTC). One whose UTC falls outside the years a
    datetime holds (0001-01-01T00:05+01:00 is year 0) is the first or last time there is: no run is nearer."""
    if moment is None or moment.tzinfo is None:
        return None if moment is None else moment.replace(tzinfo=UTC)
    try:
        return moment.astimezone(UTC)
    except OverflowError:
        return (datetime.min if moment.year == 1 else datetime.max).replace(tzinfo=UTC)


FilterDep = Annotated[repo.RunFilter, Depends(run_filter)]


@router.get("", response_model=RunsPublic)
def list_runs(
    session: SessionDep,
    jobs: JobsDep,
    settings: SettingsDep,
    filters: FilterDep,
    sort: SortKey = "-created_at",
    limit: Annotated[int, Query(ge=1, le=MAX_INT)] = 50,
    offset: Annotated[int, Query(ge=0, le=MAX_INT)] = 0,
) -> Response:
    """Runs matching every given filter, sorted and paginated (`limit` at most server_limits.max_page_size)."""
    rows, count = repo.list_runs(
        session, filters=filters, sort=sort, limit=min(limit, settings.max_page_size), offset=offset
    )
    return _json(RunsPublic(data=[public(run, jobs) for run in rows], count=count))


@router.get("/facets")
def run_facets(session: SessionDep) -> RunFacets:
    """How many runs there are, and every tag and condition with its count: what the runs can be filtered by."""
    return RunFacets.model_validate({"total": repo.count_runs(session), **repo.run_facets(session)})


@router.get("/newest")
def newest_runs(session: SessionDep, jobs: JobsDep, filters: FilterDep, by_condition: bool = False) -> RunSet:
    """The newest run of each scheme (and condition, with `by_condition`) among the runs matching the filters
    that did not fail or get cancelled: the latest complete set, as a preset asks for it ("tag=paper")."""
    rows = repo.newest_per_scheme(session, filters=filters, by_condition=by_condition)
    return RunSet(data=[public(run, jobs) for run in rows])


@router.get("/{run_id}", response_model=RunPublic)
def read_run(run_id: RunId, session: SessionDep, jobs: JobsDep) -> Response:
    return _json(public(repo.get_run(session, run_id=run_id), jobs))


@router.patch("/{run_id}")
def update_run(run_id: RunId, body: RunUpdate, session: WriteSessionDep, jobs: JobsDep) -> RunPublic:
    """Change name, tags or notes."""
    run = repo.get_run(session, run_id=run_id)
    return public(repo.update_run(session, run=run, name=body.name, tags=body.tags, notes=body.notes), jobs)


@router.post("/{run_id}/cancel")
def cancel_run(run_id: RunId, session: WriteSessionDep, jobs: JobsDep) -> RunPublic:
    """Cancel a queued or running run; 409 if it has finished."""
    run = repo.get_run(session, run_id=run_id)
    if not jobs.cancel(session=session, run_id=run.id):
        raise Conflict(f"run {run_id} has already finished ({repo.get_run(session, run_id=run_id).status})")
    return public(repo.get_run(session, run_id=run_id), jobs)


@router.delete("/{run_id}", status_code=status.HTTP_204_NO_CONTENT)
def delete_run(run_id: RunId, session: WriteSessionDep, jobs: JobsDep, finished: FinishedReadsDep) -> Response:
    """Delete a run (cancelling it first if it is still active) with its metrics and signals."""
    run = repo.get_run(session, run_id=run_id)
    if run.status in (RunStatus.queued, RunStatus.running):
        jobs.cancel(session=session, run_id=run.id)
    repo.delete_run(session, run=repo.get_run(session, run_id=run_id))
    finished.forget(run_id)
    return Response(status_code=status.HTTP_204_NO_CONTENT)


@router.post("/{run_id}/clone", status_code=status.HTTP_202_ACCEPTED)
def clone_run(
    run_id: RunId, body: RunClone, session: WriteSessionDep, jobs: JobsDep, settings: SettingsDep
) -> RunPublic:
    """A new run with the old spec, `overrides` merged in."""
    run = repo.get_run(session, run_id=run_id)
    problem = prepared(merged(run.spec, body.overrides))
    tags = run.tags if body.tags is None else body.tags
    name = body.name or f"{run.name} (clone)"
    return _submit(session, jobs, settings, problem=problem, name=name, tags=tags, notes="")
