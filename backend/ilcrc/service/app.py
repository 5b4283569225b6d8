"""The app factory: `create_app(settings)` wires the store, the jobs, the viewer and the routes."""

from __future__ import annotations

import logging
import os
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from .. import __version__
from ..engine import solutions
from . import security
from .db import make_engine, make_sessionmaker, upgrade_to_head
from .errors import ServiceError
from .events import EventHub
from .jobs import ProcessPool
from .limits import BodySizeLimit
from .routes import designs, meta, run_data, run_events, runs
from .runner import JobManager
from .settings import Settings
from .viewer_source import StoreSource

__all__ = ["create_app"]

log = logging.getLogger(__name__)


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    settings: Settings = app.state.settings
    os.environ[solutions.ENV] = str(settings.solution_store())  # before the workers' forkserver starts
    engine = make_engine(settings.database_url)
    upgrade_to_head(engine, settings.migrations_dir)
    app.state.sessions = make_sessionmaker(engine)
    app.state.jobs = JobManager(
        executor=ProcessPool(settings.workers, cancel_grace_s=settings.cancel_grace_s),
        sessions=app.state.sessions,
        hub=EventHub(),
    )
    app.state.jobs.start()
    viewer = _start_viewer(app, settings)
    try:
        yield
    finally:
        if viewer is not None:
            viewer.stop()
        app.state.jobs.shutdown()
        engine.dispose()


def _start_viewer(app: FastAPI, settings: Settings) -> Any:
    """The viser view on its own port (None when `viewer_port` is None)."""
    app.state.viewer_port = settings.viewer_port
    if settings.viewer_port is None:
        return None
    from ..viewer import start_viewer

    handle = start_viewer(StoreSource(app.state.sessions), host=settings.host, port=settings.viewer_port,
                          origins=security.viewer_policy(settings))
    app.state.viewer_port = handle.port
    return handle


async def _service_error(_request: Request, exc: ServiceError) -> JSONResponse:
    return JSONResponse({"detail": exc.message}, status_code=exc.status_code)


def create_app(settings: Settings) -> FastAPI:
    """The FastAPI app; the database, the worker pool and the viewer start with its lifespan."""
    app = FastAPI(title="ilcrc", version=__version__, lifespan=_lifespan,
                  description="Design and simulate ILC and RC runs; see docs/api.md.")  # fmt: skip
    app.state.settings = settings
    app.add_middleware(BodySizeLimit, max_bytes=settings.max_request_bytes)
    security.install(app, settings)  # outermost: Host, Origin and token checks before the body is read
    app.add_exception_handler(ServiceError, _service_error)  # type: ignore[arg-type]
    api = APIRouter(prefix="/api")
    for module in (runs, run_data, run_events, designs, meta):
        api.include_router(module.router)
    app.include_router(api)
    if settings.web_dir.is_dir():
        app.mount("/", StaticFiles(directory=settings.web_dir, html=True), name="web")
    else:
        log.warning("no dashboard: %s is not a directory", settings.web_dir)
    return app
