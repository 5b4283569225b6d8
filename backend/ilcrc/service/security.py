"""Who may talk to the service: the Host allow-list, the same-origin rule for mutations, the API token.

Every request (HTTP or websocket) must name an allowed host in its `Host` header (port ignored): the
loopback names, the bound address when it is a specific one, and `allowed_hosts`
(`ILCRC_ALLOWED_HOSTS`). Anything else is 400: a page on `evil.example` that re-points its DNS name at
127.0.0.1 (DNS rebinding) still sends `Host: evil.example`.

A mutating request (POST, PUT, PATCH, DELETE: the methods a route may change something with) must also

1. come from this service's own pages: no `Origin` (not a browser), or an `Origin` whose host:port is
   the request's `Host`, or one listed in `allowed_origins` (`ILCRC_ALLOWED_ORIGINS`); else 403;
2. be one a plain HTML form cannot send: `Content-Type: application/json` or the header
   `X-Requested-With: ilcrc` (both make a browser ask first, and the service answers no cross-origin
   preflight); else 415 (another content type) or 403 (none);
3. carry `Authorization: Bearer <token>` when `api_token` (`ILCRC_API_TOKEN`) is set; else 401.

Off loopback the token is not optional: `ilcrc serve --host 0.0.0.0` without one refuses to start
(`startup_problem`). Refusals are JSON `{"detail": ...}` saying which rule and how to satisfy it. Other
methods (TRACE, or one no route takes) pass on to the routes, which answer 405 naming the methods they take.

A GET that would also pass rules 1 to 3 may store what it computed (`writes_allowed`: the analysis of
`GET /api/runs/{id}/analysis`); any other GET is answered the same but changes nothing.
"""

from __future__ import annotations

import hmac
import json
from typing import TYPE_CHECKING, Any

from starlette.types import ASGIApp, Receive, Scope, Send

from ..origins import Origin, OriginPolicy, host_name, is_loopback, local_hosts, split_host

if TYPE_CHECKING:
    from fastapi import FastAPI, Request

    from .settings import Settings

__all__ = [
    "TOKEN_ENV",
    "InsecureBinding",
    "RequestGuard",
    "allowed_hosts",
    "install",
    "startup_problem",
    "token_required",
    "viewer_policy",
    "writes_allowed",
]

TOKEN_ENV = "ILCRC_API_TOKEN"
MUTATING_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
_WRITES_ALLOWED = "ilcrc.writes_allowed"


class InsecureBinding(RuntimeError):
    """The settings would expose the service to the network without an API token (or are invalid)."""


def allowed_hosts(settings: Settings) -> frozenset[str]:
    """Host names the service answers to: loopback, the bound address if specific, `allowed_hosts`."""
    return local_hosts(settings.host) | {host_name(h) for h in settings.allowed_hosts}


def _token(settings: Settings) -> str:
    return settings.api_token.get_secret_value() if settings.api_token is not None else ""


def token_required(settings: Settings) -> bool:
    """Whether mutating requests need `Authorization: Bearer <token>` (what `/api/health` tells)."""
    return bool(_token(settings))


def startup_problem(settings: Settings) -> str | None:
    """Why these settings must not start (one line), or None: an allowed origin that does not parse,
    or a non-loopback address without an API token."""
    try:
        viewer_policy(settings)
    except ValueError as exc:
        return str(exc)
    if is_loopback(settings.host) or token_required(settings):
        return None
    return (
        f"refusing to listen on {settings.host} without an API token: set {TOKEN_ENV} to a long random "
        f"secret (e.g. {TOKEN_ENV}=$(python -c 'import secrets; print(secrets.token_urlsafe(32))')) "
        f"or serve on 127.0.0.1"
    )


def viewer_policy(settings: Settings) -> OriginPolicy:
    """The pages the 3D view accepts websockets from: the dashboard's hosts on the API port (the view
    adds its own port once bound), `allowed_origins`, and the origin of `viewer_url` (the view's page is
    served from there, behind a proxy, so its websocket comes from there)."""
    implied = [origin] if (origin := settings.viewer_origin()) is not None else []
    return OriginPolicy.build(
        hosts=allowed_hosts(settings), ports=[settings.port], origins=[*settings.allowed_origins, *implied]
    )


def writes_allowed(request: Request) -> bool:
    """Whether this request (a GET) meets the rules of a mutation, so that it may store what it computed."""
    return bool(request.scope.get("state", {}).get(_WRITES_ALLOWED))


def install(app: FastAPI, settings: Settings) -> None:
    """Add `RequestGuard` to `app`; raise `InsecureBinding` if the settings expose it without a token."""
    problem = startup_problem(settings)
    if problem is not None:
        raise InsecureBinding(problem)
    app.add_middleware(RequestGuard, settings=settings)


class RequestGuard:
    """ASGI middleware applying the rules of this module's docstring before anything reads the body."""

    def __init__(self, app: ASGIApp, *, settings: Settings) -> None:
        self.app = app
        self.hosts = allowed_hosts(settings)
        self.origins = OriginPolicy.build(hosts=(), ports=(), origins=settings.allowed_origins)
        self.token = _token(settings).encode()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        method = scope.get("method", "GET")
        refusal = self.refusal(method, headers)
        if refusal is None:
            if method.upper() not in MUTATING_METHODS and scope["type"] == "http":
                as_mutation = self.refusal("POST", headers)
                scope["state"] = {**scope.get("state", {}), _WRITES_ALLOWED: as_mutation is None}
            await self.app(scope, receive, send)
        elif scope["type"] == "websocket":
            await send({"type": "websocket.close", "code": 1008, "reason": refusal[1][:120]})
        else:
            await _send_json(send, *refusal)

    def refusal(self, method: str, headers: dict[str, str]) -> tuple[int, str, dict[str, str]] | None:
        """(status, detail, extra headers) if the request breaks a rule; None if it may pass."""
        host = headers.get("host", "")
        name, _port = split_host(host)
        if name not in self.hosts:
            return (
                400,
                (
                    f"Host {host!r} is not one this service answers to; if it should, add its name "
                    f"to ILCRC_ALLOWED_HOSTS"
                ),
                {},
            )
        if method.upper() not in MUTATING_METHODS:
            return None
        origin = headers.get("origin")
        if origin is not None and not self._same_origin(origin, host):
            return (
                403,
                (
                    f"cross-origin {method} refused: Origin {origin!r} is not this service's page "
                    f"(Host {host!r}); if it should be allowed, add it to ILCRC_ALLOWED_ORIGINS"
                ),
                {},
            )
        content_type = headers.get("content-type", "").partition(";")[0].strip().lower()
        if content_type != "application/json" and not headers.get("x-requested-with", "").strip():
            why = f"got Content-Type {content_type!r}" if content_type else "got neither"
            status = 415 if content_type else 403
            return (
                status,
                (f"a {method} needs Content-Type: application/json or the header X-Requested-With: ilcrc ({why})"),
                {},
            )
        if self.token:
            return self._token_refusal(headers.get("authorization", ""))
        return None

    def _same_origin(self, value: str, host: str) -> bool:
        origin = Origin.parse(value)
        return origin is not None and (origin.matches_host(host) or origin in self.origins.origins)

    def _token_refusal(self, authorization: str) -> tuple[int, str, dict[str, str]] | None:
        scheme, _, credentials = authorization.strip().partition(" ")
        challenge = {"www-authenticate": 'Bearer realm="ilcrc"'}
        if scheme.lower() != "bearer" or not credentials.strip():
            return 401, f"this service needs its API token: send Authorization: Bearer <{TOKEN_ENV}>", challenge
        if not hmac.compare_digest(credentials.strip().encode(), self.token):
            challenge["www-authenticate"] += ', error="invalid_token"'
            return 401, "wrong API token", challenge
        return None


async def _send_json(send: Send, status: int, detail: str, extra: dict[str, str]) -> None:
    body = json.dumps({"detail": detail}).encode()
    headers: list[Any] = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    headers += [(k.encode(), v.encode()) for k, v in extra.items()]
    await send({"type": "http.response.start", "status": status, "headers": headers})
    await send({"type": "http.response.body", "body": body})
