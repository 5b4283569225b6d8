"""The OpenAPI document (`/openapi.json`): FastAPI's, plus the error answers that come from outside the routes.

FastAPI documents what a route returns and its 422. The other answers are given around the routes
(`security`, `limits`, `failures`) or by rules every route follows, so they are added here by those rules,
each as `{"detail": "..."}` (`Problem`):

- 400, 500, 503 on every operation: a `Host` the service does not answer to; an unexpected error; the
  database busy or not answering (with `Retry-After`);
- 401, 403, 413, 415, 507 on POST, PUT, PATCH, DELETE: no or a wrong token; a foreign `Origin` or no CSRF
  header; a body over the limit; another content type; the database's disk full;
- 404 on a path with an id (no such run, trial, sweep, tuning or view), 409 on `.../cancel` (it has finished).
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

from .security import MUTATING_METHODS

__all__ = ["PROBLEM", "document"]

PROBLEM: dict[str, Any] = {
    "title": "Problem",
    "type": "object",
    "properties": {"detail": {"title": "Detail", "type": "string"}},
    "required": ["detail"],
}
_WHY = {
    400: "The Host header names a host this service does not answer to",
    401: "The API token is missing or wrong (WWW-Authenticate: Bearer)",
    403: "A foreign Origin, or neither Content-Type: application/json nor X-Requested-With",
    404: "No such resource",
    409: "It has already finished",
    413: "The request body is over max_request_bytes",
    415: "A content type other than application/json",
    500: "An unexpected error of the service",
    503: "The database is busy or not answering; repeat after Retry-After seconds",
    507: "The database's disk is full; nothing was stored",
}


def _answers(path: str, method: str) -> list[int]:
    """The statuses of the module's table for this operation."""
    codes = [400, 500, 503]
    if method in MUTATING_METHODS:
        codes += [401, 403, 413, 415, 507]
    if "{" in path:
        codes.append(404)
    if path.endswith("/cancel"):
        codes.append(409)
    return sorted(codes)


def document(app: FastAPI) -> dict[str, Any]:
    """The app's OpenAPI document (built once): FastAPI's, with the answers of the module's table. Its
    `servers` are FastAPI's: the prefix the first request came under (`root_path`: `RootPath` gives every
    request the same one)."""
    if app.openapi_schema is None:
        schema = get_openapi(
            title=app.title, version=app.version, description=app.description, routes=app.routes, servers=app.servers
        )
        schema.setdefault("components", {}).setdefault("schemas", {})["Problem"] = PROBLEM
        problem = {"application/json": {"schema": {"$ref": "#/components/schemas/Problem"}}}
        for path, operations in schema["paths"].items():
            for method, operation in operations.items():
                for code in _answers(path, method.upper()):
                    operation["responses"].setdefault(str(code), {"description": _WHY[code], "content": problem})
        app.openapi_schema = schema
    return app.openapi_schema
