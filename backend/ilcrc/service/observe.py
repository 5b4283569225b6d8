"""What each HTTP request was: an ASGI middleware that gives it an id and, when its answer has gone out,
hands a `RequestRecord` (id, method, path, route, status, duration) to the observers (the request log in
`logs`, the counters in `metrics`).

The id is the client's `X-Request-ID` when it sends a plausible one (a proxy's), else a new one; it is sent
back in `X-Request-ID`, and `REQUEST_ID` holds it while the request is served, so that every log record
made meanwhile (in the route's thread too: the thread pool copies the context) names it. An event stream
is one request: its record comes when the stream ends.
"""

from __future__ import annotations

import re
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from contextvars import ContextVar
from dataclasses import dataclass
from typing import TYPE_CHECKING

from starlette.types import ASGIApp, Message, Receive, Scope, Send

if TYPE_CHECKING:  # the log (`logs`) imports this module: it need not load FastAPI
    from fastapi import APIRouter

__all__ = ["REQUEST_ID", "RequestObserver", "RequestRecord", "templates"]

REQUEST_ID: ContextVar[str | None] = ContextVar("ilcrc_request_id", default=None)
_CLIENT_ID = re.compile(r"[A-Za-z0-9._:-]{1,64}")


@dataclass(frozen=True)
class RequestRecord:
    """One answered request. `route` is the path template that served it (`/api/runs/{run_id}`), `static`
    for the dashboard's files, `unrouted` for an `/api` path no route has (`routes/fallback.py`), `none` for a
    request refused before routing (a bad Host)."""

    request_id: str
    method: str
    path: str
    route: str
    status: int
    duration_s: float


class RequestObserver:
    """ASGI middleware; see the module docstring. A failing observer must not fail the request: observers
    are the service's own, short and exception-free."""

    def __init__(
        self,
        app: ASGIApp,
        *,
        observers: Sequence[Callable[[RequestRecord], None]],
        templates: Mapping[int, str],
    ) -> None:
        self.app = app
        self.observers = tuple(observers)
        self.templates = templates  # id(route), or id(a mounted app), -> its full path template (`routes` below)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        request_id = _request_id(scope)
        token = REQUEST_ID.set(request_id)
        status = 500  # what the client gets if the app raises before answering
        started = time.perf_counter()

        async def send_with_id(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
                message["headers"] = [*message.get("headers", []), (b"x-request-id", request_id.encode())]
            await send(message)

        try:
            await self.app(scope, receive, send_with_id)
        finally:
            record = RequestRecord(
                request_id=request_id,
                method=scope["method"],
                path=scope["path"],
                route=self._route(scope),
                status=status,
                duration_s=time.perf_counter() - started,
            )
            for observe in self.observers:
                observe(record)
            REQUEST_ID.reset(token)

    def _route(self, scope: Scope) -> str:
        """The template of the route that served the request (the router leaves the route in the scope; a
        mounted app leaves only its endpoint: named in `templates` by its id, else the dashboard's files)."""
        for served_by in (scope.get("route"), scope.get("endpoint")):
            if served_by is not None and id(served_by) in self.templates:
                return self.templates[id(served_by)]
        return "static" if "endpoint" in scope else "none"


def templates(routers: Sequence[tuple[str, APIRouter]]) -> dict[int, str]:
    """`RequestObserver`'s templates of the routes of `routers`, each included under its prefix."""
    return {id(route): prefix + route.path for prefix, router in routers for route in router.routes}  # type: ignore[attr-defined]


def _request_id(scope: Scope) -> str:
    for name, value in scope["headers"]:
        if name == b"x-request-id":
            text = value.decode("latin-1")
            if _CLIENT_ID.fullmatch(text):
                return text
    return uuid.uuid4().hex[:16]
