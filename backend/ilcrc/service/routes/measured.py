"""Measured runs (docs/api.md "Measured runs"): streamed by a bridge (`ilcrc rig bridge`), or a file uploaded.

    POST /runs/{design}/measured                 a running measured run of the design run's spec
    PUT  /runs/{measured}/measured/trials/{k}    its trial k (the next one; a stored one again is a no-op)
    POST /runs/{measured}/measured/finish        done, with the trials it has and why it ended
    POST /runs/{design}/measurements             a file of measured trials (CSV, NPZ, MAT) as a finished run

Every trial is checked against the design (axes, N, channels, finite values) before it is stored: a 422 names the
field (`["body", "axes", "x", "y"]`), and nothing of that trial is stored.
"""

from __future__ import annotations

import base64
import binascii
from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Query, Request, status
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError

from ilcrc.engine import MeasurementError, RunSpec, axis_problems, stored_spec

from .. import repository as repo
from ..db import Sessions
from ..deps import JobsDep, RunId, TrialNumber, WriteSessionDep
from ..measured import MeasuredRuns
from ..measurement_files import FileError, read_measurements
from ..schemas import MeasuredCreate, MeasuredFinish, MeasuredTrial, RunPublic
from .runs import public

__all__ = ["measurement_error", "router"]

router = APIRouter(prefix="/runs", tags=["measured"])


def _measured(request: Request) -> MeasuredRuns:
    measured: MeasuredRuns = request.app.state.measured
    return measured


def measurement_error(exc: MeasurementError, prefix: tuple[str, ...]) -> RequestValidationError:
    """The engine's MeasurementError as a 422, its dotted field under `prefix`."""
    field: list[str | int] = [int(part) if part.isdigit() else part for part in exc.field.split(".") if part]
    return RequestValidationError([{"loc": [*prefix, *field], "msg": exc.message, "type": "measurement_error"}])


@router.post("/{run_id}/measured", status_code=status.HTTP_201_CREATED)
def open_measured(
    run_id: RunId, body: MeasuredCreate, request: Request, session: WriteSessionDep, jobs: JobsDep
) -> RunPublic:
    """A measured run of run `run_id`'s design, running, expecting `trials` trials (409 if that run is itself
    measured or a baseline family)."""
    design = repo.get_run(session, run_id=run_id)
    labels = {"name": body.name or f"{design.name} (measured)", "tags": body.tags, "notes": body.notes}
    run = _measured(request).open(session, design=design, trials=body.trials, labels=labels, source=body.source)
    return public(run, jobs)


@router.put("/{run_id}/measured/trials/{k}")
def put_measured_trial(
    run_id: RunId, k: TrialNumber, body: MeasuredTrial, request: Request, session: WriteSessionDep
) -> dict[str, Any]:
    """Store trial k of a streamed measured run: `{"trial": k, "stored": true}`, or `"stored": false` when it was
    stored already (a retry); 409 for a run that is not streaming or a k that skips a trial."""
    run = repo.get_run(session, run_id=run_id)
    try:
        trial = _signals(body, stored_spec(run.spec, run.spec_version))
    except MeasurementError as exc:
        raise measurement_error(exc, ("body",)) from None
    counts = {"rig_trial": body.rig_trial, "lost": body.lost, "held": body.held, "repeated": body.repeated}
    try:
        stored = _measured(request).append(session, run=run, k=k, trial=trial, counts=counts)
    except MeasurementError as exc:  # its field is trials.<k>[.<axis>.<signal>]: the body's axes
        inside = MeasurementError(exc.field.removeprefix(f"trials.{k}").lstrip("."), exc.message)
        raise measurement_error(inside, ("body", "axes")) from None
    return {"trial": k, "stored": stored, "trials_done": run.trials_done}


@router.post("/{run_id}/measured/finish")
def finish_measured(
    run_id: RunId, body: MeasuredFinish, request: Request, session: WriteSessionDep, jobs: JobsDep
) -> RunPublic:
    """End a streamed measured run: done, with its stored trials (409 if it is not streaming)."""
    run = repo.get_run(session, run_id=run_id)
    return public(_measured(request).close(session, run=run, ended=body.ended), jobs)


def _signals(body: MeasuredTrial, spec: RunSpec) -> dict[str, dict[str, np.ndarray]]:
    """The body's base64 signals as arrays (N, channels) of the design's axes."""
    channels = {p.name: {"u": p.plant.p, "y": p.plant.m, "e": p.plant.m, "r": p.plant.m} for p in axis_problems(spec)}
    out: dict[str, dict[str, np.ndarray]] = {}
    for axis, signals in body.axes.items():
        if axis not in channels:
            raise MeasurementError(f"axes.{axis}", f"is not an axis of the design: it has {sorted(channels)}")
        out[axis] = {}
        for name, text in signals.items():
            where = f"axes.{axis}.{name}"
            if name not in channels[axis]:
                raise MeasurementError(where, "is not a signal: give y and u (r and e optional)")
            try:
                raw = base64.b64decode(text, validate=True)
            except (binascii.Error, ValueError):
                raise MeasurementError(where, "is not base64") from None
            width = channels[axis][name]
            if len(raw) % (8 * width):
                raise MeasurementError(where, f"has {len(raw)} bytes: not a whole number of rows of {width} float64")
            out[axis][name] = np.frombuffer(raw, dtype="<f8").reshape(-1, width).astype(float)
    return out


@router.post("/{run_id}/measurements", status_code=status.HTTP_201_CREATED)
async def upload_measurements(
    run_id: RunId,
    request: Request,
    jobs: JobsDep,
    name: Annotated[str | None, Query(max_length=200)] = None,
    tags: Annotated[list[str], Query(max_length=50)] = [],  # noqa: B006 (FastAPI copies query defaults)
) -> RunPublic:
    """A file of measured trials (the body: CSV, NPZ or MAT, told apart by their first bytes; up to
    `max_upload_bytes`) as a finished measured run of run `run_id`'s design. Checked whole before anything is
    stored: a 422 names the row, column or field (`["body", "rows", 17, "y_x0[m]"]`) and nothing is stored."""
    data = await request.body()
    sessions: Sessions = request.app.state.sessions
    run = await run_in_threadpool(_import, sessions, _measured(request), run_id, data, name, tags)
    return public(run, jobs)


def _import(
    sessions: Sessions, measured: MeasuredRuns, run_id: int, data: bytes, name: str | None, tags: list[str]
) -> Any:
    with sessions.write() as session:
        design = repo.get_run(session, run_id=run_id)
        try:
            read = read_measurements(data, axis_problems(stored_spec(design.spec, design.spec_version)))
        except FileError as exc:
            raise RequestValidationError([{"loc": ["body", *exc.loc], "msg": exc.msg, "type": "file_error"}]) from None
        labels = {"name": name or f"{design.name} (measured, {read.format})", "tags": tags, "notes": ""}
        source = {"tool": "upload", "format": read.format, "bytes": len(data)}
        try:
            return measured.create(session, design=design, trials=read.trials, labels=labels, source=source)
        except MeasurementError as exc:
            raise measurement_error(exc, ("body",)) from None
