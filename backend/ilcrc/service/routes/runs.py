"""/api/runs: submit, list, read, label, cancel, delete and clone runs."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Response, status
from sqlalchemy.orm import Session

from ilcrc.engine import SPEC_VERSION, RunProblem

from ...version import __version__
from .. import repository as repo
from ..deps import MAX_INT, FinishedReadsDep, JobsDep, RunId, SessionDep, SettingsDep, WriteSessionDep
from ..errors import Conflict, TooBusy
from ..models import Run, RunStatus
from ..runner import JobManager
from ..schemas import RunClone, RunCreate, RunPublic, RunsPublic, RunUpdate, SortKey
from ..settings import Settings
from ..validation import merged, prepared

__all__ = ["public", "router"]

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
    if repo.count_active(session) >= settings.max_active_runs:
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


@router.get("")
def list_runs(
    session: SessionDep,
    jobs: JobsDep,
    settings: SettingsDep,
    status: Annotated[RunStatus | None, Query()] = None,
    mode: Annotated[str | None, Query(pattern="^(ilc|rc)$")] = None,
    models: Annotated[int | None, Query(ge=1, le=2)] = None,
    error_path: Annotated[str | None, Query(pattern="^(current|previous)$")] = None,
    tag: str | None = None,
    sort: SortKey = "-created_at",
    limit: Annotated[int, Query(ge=1, le=MAX_INT)] = 50,
    offset: Annotated[int, Query(ge=0, le=MAX_INT)] = 0,
) -> RunsPublic:
    """Runs matching every given filter, sorted and paginated (`limit` at most server_limits.max_page_size)."""
    rows, count = repo.list_runs(
        session,
        status=status,
        mode=mode,
        models=models,
        error_path=error_path,
        tag=tag,
        sort=sort,
        limit=min(limit, settings.max_page_size),
        offset=offset,
    )
    return RunsPublic(data=[public(run, jobs) for run in rows], count=count)


@router.get("/{run_id}")
def read_run(run_id: RunId, session: SessionDep, jobs: JobsDep) -> RunPublic:
    return public(repo.get_run(session, run_id=run_id), jobs)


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
