"""`ilcrc serve`: the API, the dashboard and the 3D view in one process (uvicorn)."""

from __future__ import annotations

import logging

import uvicorn

from .app import create_app
from .security import startup_problem
from .settings import Settings

__all__ = ["serve"]


def serve(settings: Settings) -> None:
    """Run until interrupted; prints where the dashboard, the API docs and the 3D view are."""
    problem = startup_problem(settings)
    if problem is not None:
        raise SystemExit(f"ilcrc serve: {problem}")
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    app = create_app(settings)
    base = f"http://{settings.host}:{settings.port}"
    print(f"ilcrc {app.version}: database {settings.database_url}", flush=True)
    print(f"dashboard  {base}/   (API {base}/api, OpenAPI {base}/docs)", flush=True)
    if settings.viewer_port:
        print(f"3D view    http://{settings.host}:{settings.viewer_port}/", flush=True)
    elif settings.viewer_port == 0:
        print("3D view    on a free port (GET /api/health tells which)", flush=True)
    uvicorn.run(app, host=settings.host, port=settings.port, log_level="warning")
