"""`ilcrc serve`: the API, the dashboard and the 3D view in one process (uvicorn)."""

from __future__ import annotations

import logging
import math
import sys
from pathlib import Path

import uvicorn
from sqlalchemy.engine import make_url
from sqlalchemy.exc import SQLAlchemyError

from .app import create_app
from .db import make_engine, upgrade_to_head
from .security import startup_problem
from .settings import Settings

__all__ = ["check_database", "serve"]


def check_database(settings: Settings) -> str | None:
    """Open and migrate the database before anything starts; why it cannot be used, in one line, or None."""
    url = make_url(settings.database_url)
    sqlite_file = url.drivername.startswith("sqlite") and url.database not in (None, "", ":memory:")
    where = url.database if sqlite_file else url.render_as_string(hide_password=True)
    if sqlite_file:
        path = Path(str(url.database))
        if path.is_dir():
            return f"cannot use the database {where}: it is a directory"
        folder = next((parent for parent in path.parents if parent.exists()), None)
        if folder is not None and not folder.is_dir():
            return f"cannot use the database {where}: {folder} is a file, not a directory"
    try:
        engine = make_engine(settings.database_url, busy_timeout_ms=settings.busy_timeout_ms)
        try:
            upgrade_to_head(engine, settings.migrations_dir)
        finally:
            engine.dispose()
    except OSError as exc:  # the file's folder could not be made
        return f"cannot use the database {where}: {exc.strerror or exc} ({exc.filename or where})"
    except SQLAlchemyError as exc:
        reason = str(getattr(exc, "orig", None) or exc).splitlines()[0]
        return f"cannot use the database {where}: {reason}"
    return None


def serve(settings: Settings) -> None:
    """Run until interrupted; prints where the dashboard, the API docs and the 3D view are. A binding
    that is not safe, or a database that cannot be used, ends it at once with one line and exit status 2."""
    problem = startup_problem(settings) or check_database(settings)
    if problem is not None:
        print(f"ilcrc serve: {problem}", file=sys.stderr)
        raise SystemExit(2)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    app = create_app(settings)
    base = f"http://{settings.host}:{settings.port}"
    shown = make_url(settings.database_url).render_as_string(hide_password=True)
    print(f"ilcrc {app.version}: database {shown}", flush=True)
    print(f"dashboard  {base}/   (API {base}/api, OpenAPI {base}/docs)", flush=True)
    if settings.viewer_port:
        print(f"3D view    http://{settings.host}:{settings.viewer_port}/", flush=True)
    elif settings.viewer_port == 0:
        print("3D view    on a free port (GET /api/health tells which)", flush=True)
    # Open event streams (a dashboard tab) never end by themselves: they are closed after the grace time.
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level="warning",
        timeout_graceful_shutdown=math.ceil(settings.shutdown_grace_s),
        timeout_keep_alive=30,  # past a busy client's pause: an idle keep-alive closed mid-request is a reset
    )
