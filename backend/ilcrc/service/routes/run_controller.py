"""/api/runs/{id}/controller: the run's designed controller exported for a rig (`ilcrc.export`, issue 29).

The spec is designed again in the design pool (the same slots and 429 as `POST /api/designs`; seconds at
N = 2000), so the export is the engine's of today for the run's spec, whatever the run's status; the file says
which engine version and which spec (its hash) it comes from.
"""

from __future__ import annotations

import io
import zipfile
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError

from ilcrc.engine import EngineError, stored_spec

from .. import repository as repo
from ..db import Sessions
from ..deps import RunId

__all__ = ["router"]

router = APIRouter(prefix="/runs", tags=["runs"])

MEDIA = {"json": "application/json", "mat": "application/x-matlab-data", "c": "application/zip"}


def _spec(sessions: Sessions, run_id: int) -> dict[str, Any]:
    """The run's stored spec, checked readable by this engine (a newer format is a SpecError)."""
    with sessions.read() as session:
        run = repo.get_run(session, run_id=run_id)
        stored_spec(run.spec, run.spec_version)
        return run.spec


@router.get("/{run_id}/controller")
async def read_controller(
    run_id: RunId, request: Request, format: Annotated[Literal["json", "mat", "c"], Query()] = "json"
) -> Response:
    """The controller per axis in its stepped form (docs/design.md 3.7): `json` one document, `mat` one MAT 5 file,
    `c` a zip of ilcrc_controller.h and ilcrc_controller.c. 422 for a run whose spec has no such design (a
    classical baseline family), 429 while the design pool is full."""
    try:
        spec = await run_in_threadpool(_spec, request.app.state.sessions, run_id)
        files = await request.app.state.analyses.controller(spec, format, run_id=run_id)
    except EngineError as exc:
        msg = f"run {run_id}'s spec cannot be exported: {exc.field}: {exc.message}"
        raise RequestValidationError([{"loc": ["path", "run_id"], "msg": msg, "type": type(exc).__name__}]) from None
    if format == "c":
        body, name = _zip(files), f"run-{run_id}-controller.zip"
    else:
        ((file, body),) = files.items()
        name = f"run-{run_id}-{file}"
    headers = {"Content-Disposition": f'attachment; filename="{name}"'}
    return Response(body, media_type=MEDIA[format], headers=headers)


def _zip(files: dict[str, bytes]) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in files.items():
            archive.writestr(name, data)
    return out.getvalue()
