"""FastAPI dependencies with named aliases (`SessionDep`, `WriteSessionDep`, `JobsDep`, `SettingsDep`)."""

from __future__ import annotations

from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import Depends, Path, Request
from sqlalchemy.orm import Session

from .db import Sessions
from .finished_reads import FinishedReads
from .runner import JobManager
from .settings import Settings

__all__ = [
    "MAX_ID",
    "MAX_INT",
    "FinishedReadsDep",
    "JobsDep",
    "RunId",
    "SessionDep",
    "SettingsDep",
    "TrialNumber",
    "WriteSessionDep",
    "get_finished_reads",
    "get_jobs",
    "get_session",
    "get_settings",
    "get_write_session",
]


def _sessions(request: Request) -> Sessions:
    sessions: Sessions = request.app.state.sessions
    return sessions


async def get_session(request: Request) -> AsyncIterator[Session]:
    """A read session per request: a snapshot that takes no lock (WAL readers never wait).

    The dependencies are coroutines so that they cost no trip through the thread pool: a session connects
    at its first statement, in the route's thread, and closing it returns that connection to the pool."""
    with _sessions(request).read() as session:
        yield session


async def get_write_session(request: Request) -> AsyncIterator[Session]:
    """A write session per request: it takes the database's write lock at its first statement."""
    with _sessions(request).write() as session:
        yield session


async def get_jobs(request: Request) -> JobManager:
    jobs: JobManager = request.app.state.jobs
    return jobs


async def get_finished_reads(request: Request) -> FinishedReads:
    finished: FinishedReads = request.app.state.finished_reads
    return finished


async def get_settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


MAX_INT = 2**63 - 1  # the largest integer SQLite stores (and PostgreSQL's bigint): offsets
MAX_ID = 2**31 - 1  # ids and trial numbers are 32-bit integer columns; beyond that a request is a 422, not an overflow
RunId = Annotated[int, Path(ge=0, le=MAX_ID, description="a run's id")]
TrialNumber = Annotated[int, Path(ge=0, le=MAX_ID, description="a trial number, 1-based")]

SessionDep = Annotated[Session, Depends(get_session)]
WriteSessionDep = Annotated[Session, Depends(get_write_session)]
JobsDep = Annotated[JobManager, Depends(get_jobs)]
FinishedReadsDep = Annotated[FinishedReads, Depends(get_finished_reads)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
