"""`ilcrc serve`: the API, the dashboard and the 3D view in one process (uvicorn).

Start: the log first (`logs.configure`, so that the database's migration steps are logged), then the
settings' safety (`security.startup_problem`), then the database: opened (a server that refuses connections
is tried again for `database_wait_s`, as a PostgreSQL container that is still starting does) and migrated
(`schema.upgrade`). Any of these that fails ends the process at once with one line and exit status 2; a
database that a newer ilcrc migrated is one of them, so a container restarted `on-failure` with a limit
stops trying instead of looping.

Stop (SIGTERM, Ctrl-C): the event streams end first (`EventHub.close`), so that uvicorn's graceful shutdown
finds no request it must cancel, then the app's lifespan stops the jobs (a run they interrupt is queued
again for the next start) and the viewer.
"""

from __future__ import annotations

import logging
import math
import socket
import sys
import time

import uvicorn
from fastapi import FastAPI
from sqlalchemy.engine import make_url
from sqlalchemy.exc import OperationalError, SQLAlchemyError

from . import logs
from .db import make_engine, sqlite_path
from .schema import NewerSchema, Standing, upgrade
from .security import startup_problem
from .settings import Settings
from .store_errors import reason_of

__all__ = ["open_database", "serve"]

log = logging.getLogger(__name__)


def open_database(settings: Settings) -> str | None:
    """Open and migrate the database before anything starts; why it cannot be used, in one line, or None."""
    path = sqlite_path(settings.database_url)
    where = str(path) if path is not None else make_url(settings.database_url).render_as_string(hide_password=True)
    if path is not None:
        if path.is_dir():
            return f"cannot use the database {where}: it is a directory"
        folder = next((parent for parent in path.parents if parent.exists()), None)
        if folder is not None and not folder.is_dir():
            return f"cannot use the database {where}: {folder} is a file, not a directory"
    deadline = time.monotonic() + settings.database_wait_s
    while True:
        try:
            _migrate(settings)
            return None
        except NewerSchema as exc:
            return str(exc)
        except OSError as exc:  # the file's folder could not be made
            return f"cannot use the database {where}: {exc.strerror or exc} ({exc.filename or where})"
        except OperationalError as exc:
            reason = reason_of(exc)
            if path is not None or time.monotonic() >= deadline:  # a file does not come up by waiting
                return f"cannot use the database {where}: {reason}"
            log.warning("the database %s does not answer yet (%s); trying again", where, reason)
            time.sleep(1.0)
        except SQLAlchemyError as exc:
            return f"cannot use the database {where}: {reason_of(exc)}"


def _migrate(settings: Settings) -> None:
    engine = make_engine(settings.database_url, busy_timeout_ms=settings.busy_timeout_ms)
    try:
        before = upgrade(engine, settings.migrations_dir)
        if before.standing is Standing.current:
            log.info("database %s: at revision %s, this version's newest", before.where, before.head)
        else:
            log.info("database %s: upgraded from %s to %s", before.where, before.revision or "empty", before.head)
    finally:
        engine.dispose()


class _Server(uvicorn.Server):
    """uvicorn's server, ending the app's event streams before it waits for the open connections."""

    def __init__(self, config: uvicorn.Config, app: FastAPI) -> None:
        super().__init__(config)
        self.ilcrc_app = app

    async def shutdown(self, sockets: list[socket.socket] | None = None) -> None:
        jobs = getattr(self.ilcrc_app.state, "jobs", None)
        if jobs is not None:
            jobs.hub.close()
        await super().shutdown(sockets)


def serve(settings: Settings) -> None:
    """Run until interrupted; prints where the dashboard, the API docs and the 3D view are. A binding
    that is not safe, or a database that cannot be used, ends it at once with one line and exit status 2."""
    logs.configure(level=settings.log_level, fmt=settings.log_format)
    problem = startup_problem(settings) or open_database(settings)
    if problem is not None:
        print(f"ilcrc serve: {problem}", file=sys.stderr)
        raise SystemExit(2)
    from .app import create_app  # after the checks: a start that fails says why before the app's imports (2.5 s)

    app = create_app(settings)
    base = f"http://{settings.host}:{settings.port}{settings.root_path}"
    shown = make_url(settings.database_url).render_as_string(hide_password=True)
    print(f"ilcrc {app.version}: database {shown}", flush=True)
    print(f"dashboard  {base}/   (API {base}/api, OpenAPI {base}/docs, metrics {base}/metrics)", flush=True)
    if settings.viewer_port:
        print(f"3D view    http://{settings.host}:{settings.viewer_port}/", flush=True)
    elif settings.viewer_port == 0:
        print("3D view    on a free port (GET /api/health tells which)", flush=True)
    config = uvicorn.Config(
        app,
        host=settings.host,
        port=settings.port,
        log_config=None,  # logs.configure's handler, for uvicorn's records too
        access_log=False,  # the request log is logs.log_request
        timeout_graceful_shutdown=math.ceil(settings.shutdown_grace_s),
        timeout_keep_alive=30,  # past a busy client's pause: an idle keep-alive closed mid-request is a reset
    )
    _Server(config, app).run()
