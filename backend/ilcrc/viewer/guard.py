"""The 3D view's Origin check: a browser page may open its websocket only if it is one of the lab's.

Browsers let any page open a websocket to any port and send its own `Origin` with the upgrade, so the
check is the server's: an upgrade whose `Origin` the `OriginPolicy` does not allow gets HTTP 403 and no
websocket. A client that sends no `Origin` is not a browser page and is let through (the API does
the same). viser's page and static files (plain GETs on the same port) are not checked.

viser 1.1.1 has no public hook into its handshake: it passes its own `process_request` to the
`websockets` server it starts inside `WebsockServer._background_worker`. `guard_handshake` finds that
`websockets.asyncio.server.Server` among the locals of the task serving it on viser's event loop and
wraps its `process_request` (read afresh for every connection). If that is ever missing, it returns
False and `ViewerHandle` refuses to run without the check; tests/viewer/test_guard.py fails first.
"""

from __future__ import annotations

import asyncio
import http
import inspect
import logging
from typing import Any

import viser
import websockets.asyncio.server
from websockets.asyncio.server import ServerConnection
from websockets.http11 import Request, Response

from ..origins import OriginPolicy

__all__ = ["guard_handshake"]

log = logging.getLogger(__name__)
_INSTALL_TIMEOUT_S = 10.0


def _refusal(connection: ServerConnection, request: Request, policy: OriginPolicy) -> Response | None:
    if request.headers.get("Upgrade", "").lower() != "websocket":
        return None
    origin = request.headers.get("Origin")
    if origin is None or policy.allows(origin):
        return None
    log.warning("3D view: refused a websocket from Origin %r", origin)
    return connection.respond(http.HTTPStatus.FORBIDDEN, f"Origin {origin} may not open the 3D view\n")


def _find_websockets_server(loop: asyncio.AbstractEventLoop) -> websockets.asyncio.server.Server | None:
    for task in asyncio.all_tasks(loop):
        frame = getattr(task.get_coro(), "cr_frame", None)
        for value in frame.f_locals.values() if frame is not None else ():
            if isinstance(value, websockets.asyncio.server.Server):
                return value
    return None


def guard_handshake(server: viser.ViserServer, policy: OriginPolicy) -> bool:
    """Refuse (403) websocket upgrades from Origins `policy` does not allow; False if it cannot."""
    loop = getattr(getattr(server, "_websock_server", None), "_background_event_loop", None)
    if not isinstance(loop, asyncio.AbstractEventLoop):
        return False

    async def install() -> bool:
        target = _find_websockets_server(loop)
        if target is None:
            return False
        inner = target.process_request

        async def process_request(connection: ServerConnection, request: Request) -> Response | None:
            refusal = _refusal(connection, request, policy)
            if refusal is not None or inner is None:
                return refusal
            answer: Any = inner(connection, request)
            return await answer if inspect.isawaitable(answer) else answer

        target.process_request = process_request
        return True

    return asyncio.run_coroutine_threadsafe(install(), loop).result(timeout=_INSTALL_TIMEOUT_S)
