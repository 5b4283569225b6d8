"""/api/runs/{id}/analysis: the design analysis of a run's spec, computed once and stored.

The first request computes `engine.analyse(run.spec)` in the analysis pool (the same slots and the
same 429 as `POST /api/designs`; requests for one run meanwhile share that computation) and stores
the report in `run_analyses`; later requests read it back. A GET must not change the store for a
request that could not change it otherwise: the report is stored only when the request meets the rules
of a mutation (`security.writes_allowed`: its own pages or no browser, and the API token when one is
set); a cross-site page's or a token-less request is answered the same report, computed and not kept.
A report is keyed by the engine version that computed it: after an upgrade the next request computes it
again. The analysis depends on the spec only, so it is answered for a run in any state.

JSON has no infinity: a float of the report that is not finite (the `decay_samples` of a mode on the unit
circle, which never decays) is answered and stored as null, as `POST /api/designs` answers it.
"""

from __future__ import annotations

import json
import logging
from typing import Any

from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from pydantic_core import to_json
from sqlalchemy.exc import SQLAlchemyError

from ilcrc.engine import EngineError

from ...version import __version__
from .. import repository as repo
from ..db import Sessions
from ..deps import RunId
from ..security import writes_allowed
from ..validation import engine_error

__all__ = ["router"]

log = logging.getLogger(__name__)

router = APIRouter(prefix="/runs", tags=["runs"])


def _stored(sessions: Sessions, run_id: int) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The run's spec and its stored analysis (None if there is none yet); NotFound if no such run."""
    with sessions.read() as session:
        run = repo.get_run(session, run_id=run_id)
        return run.spec, repo.read_analysis(session, run_id=run_id, engine_version=__version__)


def _store(sessions: Sessions, run_id: int, report: dict[str, Any]) -> None:
    try:
        with sessions.write() as session:
            repo.store_analysis(session, run_id=run_id, engine_version=__version__, report=report)
    except SQLAlchemyError as exc:  # the answer stands; the next request computes it again
        log.warning("run %d: its design analysis could not be stored: %s", run_id, str(exc).splitlines()[0])


@router.get("/{run_id}/analysis")
async def read_analysis(run_id: RunId, request: Request) -> Response:
    """The `engine.analyse` report of the run's spec: eigenvalues, slowest modes, ||H||_inf, lifted map
    (computed at the first request: 429 while the design pool is full; stored for the next ones)."""
    sessions: Sessions = request.app.state.sessions
    spec, report = await run_in_threadpool(_stored, sessions, run_id)
    if report is not None:
        return Response(_json(report), media_type="application/json")
    try:
        report = await request.app.state.analyses.analyse_shared(("run", run_id), spec)
    except EngineError as exc:
        raise engine_error(exc) from None
    body = _json(report)
    if writes_allowed(request):
        await run_in_threadpool(_store, sessions, run_id, json.loads(body))
    return Response(body, media_type="application/json")


def _json(report: dict[str, Any]) -> bytes:
    """The report as JSON, a float that is not finite as null (an older service stored infinities in SQLite)."""
    return to_json(report, inf_nan_mode="null")
