"""/api/runs/{id}/metrics, /trials/{k}, /spectrum, /rig/{k} and /export: what a run computed."""

from __future__ import annotations

import csv
import io
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import APIRouter, Query, Response
from fastapi.responses import JSONResponse
from sqlalchemy.orm import Session

from ilcrc.engine import error_spectrum
from ilcrc.engine.rig.replay import trial_signals

from .. import repository as repo
from ..deps import FinishedReadsDep, JobsDep, RunId, SessionDep, TrialNumber
from ..errors import NotFound
from ..models import Run, RunKind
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


@router.get("/{run_id}/spectrum")
def read_spectrum(
    run_id: RunId, session: SessionDep, trials: Annotated[int, Query(ge=2, le=50)] = 10
) -> dict[str, Any]:
    """The error's amplitude spectrum over the last `trials` stored trials, per axis, split into the part
    that repeats from trial to trial (learnable) and the part that does not (`engine.spectrum`)."""
    run = repo.get_run(session, run_id=run_id)
    last = run.trials_done
    first = max(1, last - trials + 1)
    if last - first < 1:
        raise NotFound(f"run {run_id} has {last} stored trials; the spectrum needs two")
    dt, errors = repo.read_errors(session, run_id=run_id, first=first, last=last)
    return {"trials": [first, last], "dt": dt, "axes": {axis: error_spectrum(e, dt) for axis, e in errors.items()}}


@router.get("/{run_id}/rig/{k}", response_model=dict[str, Any])
def read_rig(run_id: RunId, k: TrialNumber, session: SessionDep, finished: FinishedReadsDep) -> Response:
    """Trial k's rig signals per axis with rig effects, regenerated from the run's spec and its stored y and u
    (`engine.rig.replay`): the input disturbances, the measurement noise, the reset error, and where on the
    encoder's rounding, the friction force and the samples at which the drive saturated; `axes` is empty
    for a run without rig effects."""
    run = repo.get_run(session, run_id=run_id)
    return finished.response(run, f"rig {k}", lambda: _rig(session, run, k))


def _rig(session: Session, run: Run, k: int) -> dict[str, Any]:
    dt, signals = repo.read_signals(session, run=run, k=k)
    if run.kind == RunKind.measured:  # the spec's seeded streams are the simulation's, not what acted on the rig
        return {"trial": k, "trials": run.trials, "dt": dt, "axes": {}, "measured": True}
    stored = {axis: (sig["y"], sig["u"]) for axis, sig in signals.items()}
    before = None
    if run.spec["scheme"].get("mode") == "rc" and k > 1:
        before = {axis: (sig["y"], sig["u"]) for axis, sig in repo.read_signals(session, run=run, k=k - 1)[1].items()}
    axes = trial_signals(run.spec, k, stored, before)
    return {"trial": k, "trials": run.trials, "dt": dt, "axes": {axis: _lists(sig) for axis, sig in axes.items()}}


def _lists(signals: dict[str, Any]) -> dict[str, Any]:
    """Arrays (N, channels) channel-major as lists; the reset error's vectors as lists."""
    return {
        name: {key: v.tolist() for key, v in x.items()} if isinstance(x, dict) else np.asarray(x).T.tolist()
        for name, x in signals.items()
    }


CSV_OR_JSON: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "csv: a row per trial (trial, mse, effort, peak, mse_<axis>...); json: the run and its metrics",
        "content": {"text/csv": {"schema": {"type": "string"}}, "application/json": {"schema": {"type": "object"}}},
    }
}


@router.get("/{run_id}/export", responses=CSV_OR_JSON)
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
