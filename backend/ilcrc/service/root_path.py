"""The service under a path prefix (`root_path`, ILCRC_ROOT_PATH=/ilcrc), as a reverse proxy serves it at
`https://lab.example/ilcrc/`.

Behind a proxy that passes the path as it is (`/ilcrc/api/runs`) and behind one that strips the prefix
(`/api/runs`) alike, the app sees the full path with `root_path` set (the ASGI convention Starlette routes
by), so the routes match either way and the OpenAPI page names its document under the prefix. `/ilcrc`
alone is redirected to `/ilcrc/`: the dashboard's URLs are relative to its page (`api/runs`, `js/main.js`),
so they resolve under the prefix only from `/ilcrc/`.
"""

from __future__ import annotations

from starlette.responses import RedirectResponse
from starlette.types import ASGIApp, Receive, Scope, Send

__all__ = ["RootPath"]


class RootPath:
    """ASGI middleware; see the module docstring. `prefix` is `Settings.root_path` (`/ilcrc`, not empty)."""

    def __init__(self, app: ASGIApp, *, prefix: str) -> None:
        self.app = app
        self.prefix = prefix

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        path: str = scope["path"]
        if path == self.prefix and scope["type"] == "http":
            query = scope.get("query_string", b"").decode("latin-1")
            await RedirectResponse(self.prefix + "/" + (f"?{query}" if query else ""))(scope, receive, send)
            return
        if not path.startswith(self.prefix + "/"):  # a proxy that strips the prefix, or a request from loopback
            raw = scope.get("raw_path") or path.encode()
            scope = dict(scope, path=self.prefix + path, raw_path=self.prefix.encode() + raw)
        await self.app(dict(scope, root_path=self.prefix), receive, send)
