"""Answers for what fails below the routes: every error is a JSON `{"detail": ...}`, and the connection stays open.

A database error (`store_errors`) names its cause: the store busy or unreachable is a 503 with
`Retry-After` (the request may be repeated as it is), its disk full a 507 (nothing was stored; repeat it once
there is room), a statement the database refused a 500. Any other exception a route raises is a 500 whose
detail says so, with the traceback in the log. The service's own errors (`errors.ServiceError`) keep their
statuses.

Starlette answers an unhandled exception with a plain-text 500 and re-raises it to the server, and uvicorn then
closes the connection, so the next request a client sends on it (keep-alive) is reset. `ErrorAnswers`
answers the exception instead and does not re-raise it: the server sees a complete response. Only an error in
a response already under way (an event stream) still ends its connection, as nothing else can.
"""

from __future__ import annotations

import logging
from typing import ClassVar

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from .errors import ServiceError, Unavailable
from .store_errors import StoreError, store_error

__all__ = ["ErrorAnswers", "InsufficientStorage", "answer_for", "install"]

log = logging.getLogger(__name__)

AWAY_RETRY_S = 5
"""`Retry-After` while the database does not answer (busy: `Unavailable`'s 1 s)."""


class InsufficientStorage(ServiceError):
    """The database's disk is full (HTTP 507): nothing was stored."""

    status_code = 507


class _Away(Unavailable):
    headers: ClassVar[dict[str, str]] = {"Retry-After": str(AWAY_RETRY_S)}


class _Refused(ServiceError):
    status_code = 500


def answer_for(problem: StoreError) -> ServiceError:
    """The client's answer to a database error of this kind."""
    match problem.kind:
        case "busy":
            return Unavailable("the database is busy (locked by another process or a long write); try again shortly")
        case "away":
            return _Away("the database is not answering (stopped, restarting or unreachable); try again shortly")
        case "full":
            return InsufficientStorage("the database's disk is full: nothing was stored; try again once there is room")
        case _:
            return _Refused("the database refused the request (an error of the service; the log has the reason)")


def _response(error: ServiceError) -> JSONResponse:
    return JSONResponse({"detail": error.message}, status_code=error.status_code, headers=error.headers)


async def _service_error(_request: Request, exc: Exception) -> JSONResponse:
    if not isinstance(exc, ServiceError):
        raise TypeError(f"not a ServiceError: {exc!r}")
    return _response(exc)


def install(app: FastAPI) -> None:
    """Answer `ServiceError`s with their status, and everything else as the module docstring says."""
    app.add_exception_handler(ServiceError, _service_error)
    app.add_middleware(ErrorAnswers)


class ErrorAnswers:
    """ASGI middleware: an exception before the response started becomes the JSON answer of this module."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def tracked(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, receive, tracked)
        except Exception as exc:
            if started:
                raise
            await _response(_error_for(scope, exc))(scope, receive, send)


def _error_for(scope: Scope, exc: Exception) -> ServiceError:
    where = f"{scope.get('method', '')} {scope.get('path', '')}"
    problem = store_error(exc)
    if problem is None:
        log.exception("%s: unexpected error", where)
        return _Refused(f"unexpected error in the service ({type(exc).__name__}); the log has the traceback")
    if problem.kind == "refused":
        log.exception("%s: the database refused the request", where)
    else:
        log.warning("%s: the database is %s: %s", where, problem.kind, problem.reason)
    return answer_for(problem)
