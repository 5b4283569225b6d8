"""The app factory: `create_app(settings)` wires the store, the jobs, the viewer and the routes."""

from __future__ import annotations

import functools
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import APIRouter, FastAPI, Request
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles
from sqlalchemy.exc import OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeout

from ..version import __version__
from . import security
from .db import is_busy, make_engine, make_sessions, upgrade_to_head
from .errors import ServiceError, Unavailable
from .events import EventHub
from .finished_reads import FinishedReads
from .jobs import AnalysisPool, Executor, ProcessPool
from .limits import BodyGuard
from .measured import MeasuredRuns
from .routes import (
    designs,
    measured,
    meta,
    preview,
    run_analysis,
    run_controller,
    run_data,
    run_events,
    runs,
    sweeps,
    tunings,
    viewer_tabs,
)
from .runner import JobManager
from .settings import Settings
from .studies.feeder import SweepFeeder
from .studies.optuna_storage import optuna_storage
from .studies.tuner import Tuner
from .viewer_source import StoreSource

__all__ = ["create_app"]

log = logging.getLogger(__name__)


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    settings: Settings = app.state.settings
    engine = make_engine(settings.database_url)
    upgrade_to_head(engine, settings.migrations_dir)
    app.state.sessions = make_sessions(engine)
    store = settings.solution_store()  # the workers share remembered Riccati solutions there
    executor = app.state.executor or _executor(settings, store)
    app.state.jobs = JobManager(
        executor=executor, sessions=app.state.sessions, hub=EventHub(), store_patience_s=settings.store_patience_s
    )
    app.state.jobs.start()
    app.state.measured = MeasuredRuns(jobs=app.state.jobs, lease_s=settings.measured_lease_s)
    app.state.measured.start()
    app.state.finished_reads = FinishedReads(settings.read_cache_bytes)
    app.state.sweeps = SweepFeeder(jobs=app.state.jobs, max_active=settings.max_active_runs)
    app.state.sweeps.start()
    app.state.tunings = Tuner(
        jobs=app.state.jobs,
        max_active=settings.max_active_runs,
        workers=settings.workers,
        storage=functools.partial(optuna_storage, settings.database_url),
    )
    app.state.tunings.start()
    app.state.analyses = AnalysisPool(settings.design_concurrency, solutions_dir=store)
    app.state.previews = AnalysisPool(settings.preview_concurrency, solutions_dir=store)
    viewer = _start_viewer(app, settings)
    try:
        yield
    finally:
        if viewer is not None:
            viewer.stop()
        app.state.analyses.shutdown()
        app.state.tunings.shutdown()
        app.state.sweeps.shutdown()
        app.state.previews.shutdown()
        app.state.measured.shutdown()
        app.state.jobs.shutdown()
        engine.dispose()


def _executor(settings: Settings, store: Path) -> Executor:
    """The Dask cluster's workers when `dask_scheduler` is set, else the local process pool."""
    if settings.dask_scheduler is not None:
        from .jobs.dask_executor import DaskExecutor  # distributed is an extra: imported only when used

        return DaskExecutor(settings.dask_scheduler, cancel_grace_s=settings.cancel_grace_s)
    return ProcessPool(
        settings.workers, cancel_grace_s=settings.cancel_grace_s, solutions_dir=store, nice=settings.worker_nice
    )


def _start_viewer(app: FastAPI, settings: Settings) -> Any:
    """The viser view on its own port (None when `viewer_port` is None)."""
    app.state.viewer_port = settings.viewer_port
    app.state.viewer = None
    if settings.viewer_port is None:
        return None
    from ..viewer import start_viewer

    handle = start_viewer(
        StoreSource(app.state.sessions.read),
        host=settings.host,
        port=settings.viewer_port,
        origins=security.viewer_policy(settings),
    )
    app.state.viewer_port = handle.port
    app.state.viewer = handle
    return handle


async def _service_error(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, ServiceError)
    return JSONResponse({"detail": exc.message}, status_code=exc.status_code, headers=exc.headers)


async def _database_error(request: Request, exc: Exception) -> JSONResponse:
    """A locked database is a 503 with a message; any other database failure stays a server error."""
    if not is_busy(exc):
        raise exc
    log.warning("%s %s: the database is busy", request.method, request.url.path)
    busy = Unavailable("the database is locked by another process or a long write; try again shortly")
    return await _service_error(request, busy)


def create_app(settings: Settings, *, executor: Executor | None = None) -> FastAPI:
    """The FastAPI app; the database, the worker pools and the viewer start with its lifespan. Runs go
    to `executor` if given (tests), else to the Dask cluster of `settings.dask_scheduler` if set, else to
    a local process pool of `settings.workers`."""
    app = FastAPI(
        title="ilcrc",
        version=__version__,
        lifespan=_lifespan,
        description="Design and simulate ILC and RC runs; see docs/api.md.",
    )
    app.state.settings = settings
    app.state.executor = executor
    app.add_middleware(BodyGuard, max_bytes=settings.max_request_bytes, upload_bytes=settings.max_upload_bytes)
    security.install(app, settings)  # outermost: Host, Origin and token checks before the body is read
    app.add_exception_handler(ServiceError, _service_error)
    app.add_exception_handler(OperationalError, _database_error)
    app.add_exception_handler(PoolTimeout, _database_error)
    api = APIRouter(prefix="/api")
    routes = [runs, run_data, run_analysis, run_controller, measured, run_events, sweeps, tunings, designs, preview]
    for module in (*routes, viewer_tabs, meta):
        api.include_router(module.router)
    app.include_router(api)
    if settings.web_dir.is_dir():
        app.mount("/", StaticFiles(directory=settings.web_dir, html=True), name="web")
    else:
        log.warning("no dashboard: %s is not a directory", settings.web_dir)
    return app
