"""What `/api/...` answers when no route takes the request: the methods a path has, or that it has none.

Mounted at `/api` after the routes (so only what they leave comes here) and before the dashboard's static
files at `/` (which would otherwise answer an API path with a plain-text 404, or 405 `Allow: GET, HEAD`):

- a path no route has: 404 `{"detail": ...}`;
- `OPTIONS` on a path routes have: 204 with `Allow:` its methods and OPTIONS (no CORS headers: the service
  answers no cross-origin preflight, so a browser refuses a cross-origin request after it);
- any other method on such a path (TRACE, or GET on a POST-only path): 405 with `Allow:` and a detail that
  names the methods.
"""

from __future__ import annotations

from fastapi.responses import JSONResponse, Response
from starlette.routing import Match, Mount
from starlette.types import Receive, Scope, Send

__all__ = ["unrouted"]

_METHODS = ("DELETE", "GET", "HEAD", "PATCH", "POST", "PUT")


def _methods(scope: Scope) -> set[str]:
    """The methods the app's routes (not its mounts: this one, the static files) take on this path."""
    routes = [route for route in scope["app"].routes if not isinstance(route, Mount)]
    app_scope = {**scope, "root_path": scope.get("app_root_path", "")}  # as the app's router saw the request
    return {
        method
        for method in _METHODS
        if any(route.matches({**app_scope, "method": method})[0] == Match.FULL for route in routes)
    }


async def unrouted(scope: Scope, receive: Receive, send: Send) -> None:
    """The ASGI app of this module's docstring."""
    method, path = scope.get("method", ""), scope["path"]
    methods = _methods(scope)
    response: Response
    if not methods:
        response = JSONResponse({"detail": f"no such API path: {path} (docs/api.md lists them)"}, status_code=404)
    else:
        allow = ", ".join(sorted(methods | {"OPTIONS"}))
        if method == "OPTIONS":
            response = Response(status_code=204, headers={"Allow": allow})
        else:
            detail = f"{method} is not a method of {path}; it takes {allow}"
            response = JSONResponse({"detail": detail}, status_code=405, headers={"Allow": allow})
    await response(scope, receive, send)
