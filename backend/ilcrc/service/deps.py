"""FastAPI dependencies with named aliases (`SessionDep`, `JobsDep`, `SettingsDep`)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from .runner import JobManager
from .settings import Settings

__all__ = ["SessionDep", "JobsDep", "SettingsDep", "get_session", "get_jobs", "get_settings"]


def get_session(request: Request) -> Iterator[Session]:
    """A session per request, from the app's session factory."""
    with request.app.state.sessions() as session:
        yield session


def get_jobs(request: Request) -> JobManager:
    return request.app.state.jobs


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


SessionDep = Annotated[Session, Depends(get_session)]
JobsDep = Annotated[JobManager, Depends(get_jobs)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
