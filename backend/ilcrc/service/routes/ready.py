"""/api/ready: whether the service can do its work now, for a container's HEALTHCHECK and a load balancer:
its database answers (within `CHECK_TIMEOUT_S`; a SQLite file must still be where it was opened) and its
runs can be computed (the store's writer and the executor run). 200 when both hold, else 503 with the
reason of each; `/api/health` stays the liveness check (the process answers), which needs neither.
"""

from __future__ import annotations

import asyncio
import time
from typing import Any

from fastapi import APIRouter, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse
from sqlalchemy.exc import SQLAlchemyError

from .. import repository as repo
from ..db import Sessions, sqlite_path
from ..runner import JobManager
from ..store_errors import reason_of

__all__ = ["CHECK_TIMEOUT_S", "router"]

router = APIRouter(tags=["meta"])

CHECK_TIMEOUT_S = 3.0


def _ping(sessions: Sessions, database_url: str) -> None:
    path = sqlite_path(database_url)
    if path is not None and not path.is_file():  # open connections would still answer from the deleted file
        raise FileNotFoundError(f"the SQLite file {path} is gone")
    with sessions.read() as session:
        repo.ping(session)


async def _database(sessions: Sessions, database_url: str) -> dict[str, Any]:
    started = time.perf_counter()
    try:
        await asyncio.wait_for(run_in_threadpool(_ping, sessions, database_url), CHECK_TIMEOUT_S)
    except TimeoutError:
        return {"ok": False, "reason": f"no answer within {CHECK_TIMEOUT_S:g} s"}
    except FileNotFoundError as exc:
        return {"ok": False, "reason": str(exc)}
    except SQLAlchemyError as exc:
        return {"ok": False, "reason": reason_of(exc)}
    return {"ok": True, "ms": round(1000 * (time.perf_counter() - started), 1)}


def _workers(jobs: JobManager, workers: int) -> dict[str, Any]:
    problem = jobs.problem()
    return {"ok": True, "workers": workers} if problem is None else {"ok": False, "reason": problem}


@router.get(
    "/ready",
    responses={503: {"description": "the database or the workers cannot serve now (the reasons are in the body)"}},
)
async def ready(request: Request) -> JSONResponse:
    """`{"status": "ready" | "unavailable", "database": {"ok", "ms" | "reason"}, "workers": {"ok", "workers" |
    "reason"}}`, 200 when both are ok, else 503."""
    state = request.app.state
    checks = {
        "database": await _database(state.sessions, state.settings.database_url),
        "workers": _workers(state.jobs, state.settings.workers),
    }
    ok = all(check["ok"] for check in checks.values())
    return JSONResponse({"status": "ready" if ok else "unavailable", **checks}, status_code=200 if ok else 503)
