"""The app factory: `create_app(settings)` wires the store, the jobs, the viewer and the routes."""

from __future__ import annotations

import functools
import gc
import logging
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import APIRouter, FastAPI
from fastapi.staticfiles import StaticFiles

from ..version import __version__
from . import failures, logs, openapi, schema, security
from . import repository as repo
from .db import Sessions, make_engine, make_sessions
from .events import EventHub
from .finished_reads import FinishedReads
from .headers import SecurityHeaders
from .jobs import AnalysisPool, Executor, ProcessPool
from .limits import BodyGuard
from .measured import MeasuredRuns
from .metrics import ServiceMetrics
from .metrics import router as metrics_router
from .observe import RequestObserver, templates
from .root_path import RootPath
from .routes import (
    designs,
    fallback,
    measured,
    meta,
    preview,
    ready,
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
from .studies.driver import StudyDriver
from .viewer_source import StoreSource

__all__ = ["create_app"]

log = logging.getLogger(__name__)


@functools.cache
def _freeze_startup_heap() -> None:
    """Leave what starting made (modules, the catalog, mappers, the dashboard's files) out of every later
    garbage collection: its garbage collected, the rest frozen (`gc.freeze`), once per process. Without it
    each collection of the oldest generation walks all of it, about 150 ms, and the requests in flight wait
    for it: bench/runs_list.py's filtered pages at 10 000 runs had a p99 of 170 ms against a p50 of 20 ms."""
    gc.collect()
    gc.freeze()


@asynccontextmanager
async def _lifespan(app: FastAPI) -> AsyncIterator[None]:
    settings: Settings = app.state.settings
    engine = make_engine(settings.database_url, busy_timeout_ms=settings.busy_timeout_ms)
    schema.upgrade(engine, settings.migrations_dir)  # a database a newer ilcrc migrated is refused, untouched
    app.state.sessions = make_sessions(engine)
    app.state.metrics.watch_store(engine, functools.partial(_runs_by_status, app.state.sessions))
    store = settings.solution_store()  # the workers share remembered Riccati solutions there
    executor = app.state.executor or _executor(settings, store)
    app.state.jobs = JobManager(
        executor=executor, sessions=app.state.sessions, hub=EventHub(), store_patience_s=settings.store_patience_s
    )
    app.state.jobs.start()
    app.state.measured = MeasuredRuns(jobs=app.state.jobs, lease_s=settings.measured_lease_s)
    app.state.measured.start()
    app.state.finished_reads = FinishedReads(settings.read_cache_bytes)
    app.state.studies = StudyDriver(jobs=app.state.jobs, max_active=settings.max_active_runs, workers=settings.workers)
    app.state.studies.start()
    app.state.analyses = AnalysisPool(settings.design_concurrency, solutions_dir=store)
    app.state.previews = AnalysisPool(settings.preview_concurrency, solutions_dir=store)
    viewer = _start_viewer(app, settings)
    _freeze_startup_heap()
    try:
        yield
    finally:
        app.state.jobs.stopping()  # every store write from here on gives up within the drain time
        if viewer is not None:
            viewer.stop()
        app.state.analyses.shutdown()
        app.state.studies.shutdown()
        app.state.previews.shutdown()
        app.state.measured.shutdown()
        app.state.jobs.shutdown()
        engine.dispose()


def _runs_by_status(sessions: Sessions) -> dict[str, int]:
    with sessions.read() as session:
        return repo.count_by_status(session)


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
    app.state.metrics = ServiceMetrics(workers=settings.workers)
    app.openapi = functools.partial(openapi.document, app)  # type: ignore[method-assign]
    app.add_middleware(BodyGuard, max_bytes=settings.max_request_bytes, upload_bytes=settings.max_upload_bytes)
    security.install(app, settings)  # Host, Origin and token checks before the body is read
    failures.install(app)  # around both: an error anywhere inside is a JSON answer (a database's names its cause)
    app.add_middleware(SecurityHeaders, viewer_origin=settings.viewer_origin())  # on every answer
    api = APIRouter(prefix="/api")
    modules = (
        runs,
        run_data,
        run_analysis,
        run_controller,
        measured,
        run_events,
        sweeps,
        tunings,
        designs,
        preview,
        viewer_tabs,
        meta,
        ready,
    )
    for module in modules:
        api.include_router(module.router)
    app.include_router(api)
    app.include_router(metrics_router)
    app.mount("/api", fallback.unrouted)  # what the routes leave: 404, 405 or OPTIONS with the path's methods
    # outside the guard and the error answers: every request is logged and counted, a refused one too (observe.py)
    routes = templates([("/api", module.router) for module in modules] + [("", metrics_router)])
    routes[id(fallback.unrouted)] = "unrouted"  # the fallback's answers: one series, not one per path asked for
    app.add_middleware(RequestObserver, observers=[logs.log_request, app.state.metrics.observe], templates=routes)
    if settings.root_path:  # outermost: everything inside sees the path under the prefix
        app.add_middleware(RootPath, prefix=settings.root_path)
    if settings.web_dir.is_dir():
        app.mount("/", StaticFiles(directory=settings.web_dir, html=True), name="web")
    else:
        log.warning("no dashboard: %s is not a directory", settings.web_dir)
    return app
