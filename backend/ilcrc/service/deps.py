"""FastAPI dependencies with named aliases (`SessionDep`, `WriteSessionDep`, `JobsDep`, `SettingsDep`)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Path, Request
from sqlalchemy.orm import Session

from .db import Sessions
from .runner import JobManager
from .settings import Settings

__all__ = [
    "MAX_ID",
    "MAX_INT",
    "JobsDep",
    "RunId",
    "SessionDep",
    "SettingsDep",
    "TrialNumber",
    "WriteSessionDep",
    "get_jobs",
    "get_session",
    "get_settings",
    "get_write_session",
]


def _sessions(request: Request) -> Sessions:
    sessions: Sessions = request.app.state.sessions
    return sessions


def get_session(request: Request) -> Iterator[Session]:
    """A read session per request: a snapshot that takes no lock (WAL readers never wait)."""
    with _sessions(request).read() as session:
        yield session


def get_write_session(request: Request) -> Iterator[Session]:
    """A write session per request: it takes the database's write lock at its first statement."""
    with _sessions(request).write() as session:
        yield session


def get_jobs(request: Request) -> JobManager:
    jobs: JobManager = request.app.state.jobs
    return jobs


def get_settings(request: Request) -> Settings:
    settings: Settings = request.app.state.settings
    return settings


MAX_INT = 2**63 - 1  # the largest integer SQLite stores (and PostgreSQL's bigint): offsets
MAX_ID = 2**31 - 1  # ids and trial numbers are 32-bit integer columns; beyond that a request is a 422, not an overflow
RunId = Annotated[int, Path(ge=0, le=MAX_ID, description="a run's id")]
TrialNumber = Annotated[int, Path(ge=0, le=MAX_ID, description="a trial number, 1-based")]

SessionDep = Annotated[Session, Depends(get_session)]
WriteSessionDep = Annotated[Session, Depends(get_write_session)]
JobsDep = Annotated[JobManager, Depends(get_jobs)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
