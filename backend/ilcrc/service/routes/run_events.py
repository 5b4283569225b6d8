"""/api/runs/{id}/events: server-sent events, progress per trial, then done | failed | cancelled."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

from fastapi import APIRouter
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import StreamingResponse
from sqlalchemy.orm import Session, sessionmaker

from .. import repository as repo
from ..deps import JobsDep, RunId
from ..events import SHUTDOWN, RunEvent
from ..models import FINISHED, Run
from ..runner import JobManager

__all__ = ["router"]

router = APIRouter(prefix="/runs", tags=["runs"])

KEEPALIVE_S = 15.0


def final_event(run: Run) -> RunEvent:
    """The closing event of a finished run."""
    data = {"status": run.status} | ({"error": run.error} if run.status == "failed" else {})
    return RunEvent(run.status, data)


def _load(sessions: sessionmaker[Session], run_id: int) -> Run:
    with sessions() as session:
        return repo.get_run(session, run_id=run_id)


async def _stream(run_id: int, jobs: JobManager) -> AsyncIterator[str]:
    """The run's events; a client that goes away ends it (Starlette cancels it, or the next write fails), and
    so does the service's shutdown (`SHUTDOWN`: the stream ends cleanly, without a closing event)."""
    with jobs.hub.subscribe(run_id) as queue:
        run = await run_in_threadpool(_load, jobs.sessions.read, run_id)
        if run.status in FINISHED:
            yield final_event(run).encode()
            return
        live = jobs.hub.progress(run_id)
        seen = 0  # the last trial sent: trials queued while the stream opened are not sent twice
        if live is not None:
            seen = live[0]
            yield RunEvent("progress", {"trial": live[0], "trials": live[1], "mse": None}).encode()
        while True:
            try:
                event = await asyncio.wait_for(queue.get(), timeout=KEEPALIVE_S)
            except TimeoutError:
                yield ": keep-alive\n\n"
                continue
            # the events already waiting go out with it, in one write: trials end faster than a write per trial
            chunk = [event]
            while not chunk[-1].final and not queue.empty():
                chunk.append(queue.get_nowait())
            fresh = []
            for item in chunk:
                if item is SHUTDOWN:
                    break
                if item.kind == "progress":
                    if item.data["trial"] <= seen:  # queued while the stream opened: sent as the snapshot
                        continue
                    seen = item.data["trial"]
                fresh.append(item)
            if fresh:
                yield "".join(item.encode() for item in fresh)
            if chunk[-1].final:  # the run's closing event, or SHUTDOWN
                return


@router.get("/{run_id}/events", response_class=StreamingResponse)
async def run_events(run_id: RunId, jobs: JobsDep) -> StreamingResponse:
    """Progress of every trial as it finishes; for a finished run only the closing event."""
    await run_in_threadpool(_load, jobs.sessions.read, run_id)  # 404 before the stream starts
    headers = {"Cache-Control": "no-cache", "X-Accel-Buffering": "no"}
    return StreamingResponse(_stream(run_id, jobs), media_type="text/event-stream", headers=headers)
