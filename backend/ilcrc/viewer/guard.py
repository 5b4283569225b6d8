"""The 3D view's request checks: the Host it answers to, the pages that may open its websocket and frame it.

Every request (viser's page, its static files, the websocket upgrade) must name one of the policy's hosts
in its `Host` header (port ignored), as the API asks (service/security.py): anything else is 400, so a
DNS-rebound name cannot read the view. Browsers let any page open a websocket to any port and send its
own `Origin` with the upgrade, so that check is the server's too: an upgrade whose `Origin` the
`OriginPolicy` does not allow gets HTTP 403 and no websocket. A client that sends no `Origin` is not a
browser page and is let through (the API does the same). viser's pages carry
`Content-Security-Policy: frame-ancestors 'self' <the policy's pages>` (the dashboard frames the view from
another port; a page named by an IPv6 address cannot be listed, so a dashboard opened as `http://[::1]:8000`
shows the view only through its own link), `X-Content-Type-Options: nosniff` and
`Referrer-Policy: same-origin`; no `X-Frame-Options`, which cannot name another origin (browsers that
know frame-ancestors ignore it anyway).

viser 1.1.1 has no public hook into its handshake: it passes its own `process_request` to the
`websockets` server it starts inside `WebsockServer._background_worker`. `guard_handshake` finds that
`websockets.asyncio.server.Server` among the locals of the task serving it on viser's event loop and
wraps its `process_request` (read afresh for every connection; viser's answers its page and files). If
that is ever missing, it returns False and `ViewerHandle` refuses to run without the checks;
tests/viewer/test_guard.py fails first.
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

from ..origins import OriginPolicy, split_host

__all__ = ["guard_handshake"]

log = logging.getLogger(__name__)
_INSTALL_TIMEOUT_S = 10.0


def _refusal(connection: ServerConnection, request: Request, policy: OriginPolicy) -> Response | None:
    host = request.headers.get("Host", "")
    if split_host(host)[0] not in policy.hosts:
        log.warning("3D view: refused a request for Host %r", host)
        return connection.respond(http.HTTPStatus.BAD_REQUEST, f"Host {host!r} is not one this view answers to\n")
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
    """Refuse requests for hosts `policy` does not list (400) and websocket upgrades from Origins it does not
    allow (403), and add the headers of the module docstring to viser's answers; False if it cannot."""
    loop = getattr(getattr(server, "_websock_server", None), "_background_event_loop", None)
    if not isinstance(loop, asyncio.AbstractEventLoop):
        return False

    headers = {
        "Content-Security-Policy": " ".join(["frame-ancestors 'self'", *policy.csp_sources()]),
        "X-Content-Type-Options": "nosniff",
        "Referrer-Policy": "same-origin",
    }

    async def install() -> bool:
        target = _find_websockets_server(loop)
        if target is None:
            return False
        inner = target.process_request

        async def process_request(connection: ServerConnection, request: Request) -> Response | None:
            answer: Any = _refusal(connection, request, policy)
            if answer is None and inner is not None:
                answer = inner(connection, request)
                answer = await answer if inspect.isawaitable(answer) else answer
            if answer is not None:
                for name, value in headers.items():
                    answer.headers[name] = value
            return answer

        target.process_request = process_request
        return True

    return asyncio.run_coroutine_threadsafe(install(), loop).result(timeout=_INSTALL_TIMEOUT_S)
