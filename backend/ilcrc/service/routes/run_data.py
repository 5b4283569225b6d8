"""/api/runs/{id}/metrics, /trials/{k} and /export: what a run computed."""

from __future__ import annotations

import csv
import io
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Response
from fastapi.responses import JSONResponse

from .. import repository as repo
from ..deps import FinishedReadsDep, JobsDep, RunId, SessionDep, TrialNumber
from .runs import public

__all__ = ["router"]

router = APIRouter(prefix="/runs", tags=["runs"])


@router.get("/{run_id}/metrics", response_model=dict[str, Any])
def read_metrics(run_id: RunId, session: SessionDep, finished: FinishedReadsDep) -> Response:
    """Per-trial MSE, effort and peak |e|, overall and per axis (MSE per channel too)."""
    run = repo.get_run(session, run_id=run_id)
    return finished.response(run, "metrics", lambda: repo.read_metrics(session, run=run))


@router.get("/{run_id}/trials/{k}", response_model=dict[str, Any])
def read_trial(run_id: RunId, k: TrialNumber, session: SessionDep, finished: FinishedReadsDep) -> Response:
    """Signals r, y, u, e of trial k (1-based) per axis, one list of N samples per channel."""
    run = repo.get_run(session, run_id=run_id)
    return finished.response(run, f"trial {k}", lambda: repo.read_trial(session, run=run, k=k))


@router.get("/{run_id}/export")
def export_run(
    run_id: RunId, session: SessionDep, jobs: JobsDep, format: Annotated[Literal["csv", "json"], Query()] = "csv"
) -> Response:
    """The run's metrics as CSV (one row per trial) or JSON (the run and its metrics)."""
    run = repo.get_run(session, run_id=run_id)
    metrics = repo.read_metrics(session, run=run)
    filename = f"run-{run_id}.{format}"
    headers = {"Content-Disposition": f'attachment; filename="{filename}"'}
    if format == "json":
        body = {"run": public(run, jobs).model_dump(mode="json"), "metrics": metrics}
        return JSONResponse(body, headers=headers)
    return Response(_csv(metrics), media_type="text/csv", headers=headers)


def _csv(metrics: dict[str, Any]) -> str:
    axes = sorted(metrics["axes"])
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["trial", "mse", "effort", "peak", *(f"mse_{axis}" for axis in axes)])
    for k in range(metrics["trials_done"]):
        per_axis = [repr(metrics["axes"][axis]["mse"][k]) for axis in axes]
        writer.writerow([k + 1, *(repr(metrics[key][k]) for key in ("mse", "effort", "peak")), *per_axis])
    return out.getvalue()
