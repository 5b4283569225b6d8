"""Security headers on every answer of the service: what a browser may load into the dashboard, and who may frame it.

The dashboard (`web/`) loads its own scripts and stylesheet, the vendored plotly, and the 3D view in a frame
on the viewer's port (or `viewer_url`); it talks to `/api` only. So its Content-Security-Policy is

    default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:;
    connect-src 'self'; frame-src <the view's origin>; object-src 'none'; base-uri 'none';
    form-action 'self'; frame-ancestors 'self'

The view's origin is the request's host on the viewer's port (a browser uses the page's scheme for it; a
dashboard opened by an IPv6 address, which CSP cannot name, frames that port on any host), or the origin
of `viewer_url` when that is set. Scripts are only the service's own files: no inline script,
no `eval`. Styles may be inline: plotly creates a `<style>` element for its rules and writes `style`
attributes into its SVG text, and the runs table hides columns with a `<style>` element of its own
(measured: Chromium refuses each of them under `style-src 'self'`); an injected style cannot run code.
tests/browser/test_csp.py checks the dashboard works under this policy with no violation.
FastAPI's own documentation pages (`/docs`, `/redoc`) load Swagger UI and ReDoc from their CDN with an inline
script; they get `frame-ancestors 'self'` only.

Every answer also carries `X-Frame-Options: SAMEORIGIN` (the older browsers' frame-ancestors),
`X-Content-Type-Options: nosniff` and `Referrer-Policy: same-origin`. The 3D view's own port sets its
headers itself (`viewer/guard.py`).
"""

from __future__ import annotations

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from ..origins import csp_source, split_host

__all__ = ["SecurityHeaders", "dashboard_policy"]

COMMON = {
    "x-frame-options": "SAMEORIGIN",
    "x-content-type-options": "nosniff",
    "referrer-policy": "same-origin",
}
_DOCS_PATHS = frozenset({"/docs", "/docs/oauth2-redirect", "/redoc"})
_DOCS_POLICY = "frame-ancestors 'self'"


def dashboard_policy(view: str | None) -> str:
    """The dashboard's Content-Security-Policy, framing `view` (a CSP source; None: no frame at all)."""
    frame = view or "'none'"
    return "; ".join(
        (
            "default-src 'self'",
            "script-src 'self'",
            "style-src 'self' 'unsafe-inline'",
            "img-src 'self' data: blob:",
            "connect-src 'self'",
            f"frame-src {frame}",
            "object-src 'none'",
            "base-uri 'none'",
            "form-action 'self'",
            "frame-ancestors 'self'",
        )
    )


class SecurityHeaders:
    """ASGI middleware: the headers of this module's docstring on every HTTP answer (set, never doubled)."""

    def __init__(self, app: ASGIApp, *, viewer_origin: str | None) -> None:
        self.app = app
        self.viewer_origin = viewer_origin  # `Settings.viewer_origin()`: that of `viewer_url`, None when unset

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        route = scope["path"].removeprefix(scope.get("root_path", ""))  # the path under a proxy's prefix
        policy = _DOCS_POLICY if route in _DOCS_PATHS else dashboard_policy(self._view(scope))
        extra = {**COMMON, "content-security-policy": policy}

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                kept = [(k, v) for k, v in message.get("headers", []) if k.decode("latin-1").lower() not in extra]
                message = {**message, "headers": kept + [(k.encode(), v.encode()) for k, v in extra.items()]}
            await send(message)

        await self.app(scope, receive, with_headers)

    def _view(self, scope: Scope) -> str | None:
        """The 3D view's origin as a CSP source: `viewer_url`'s, else the request's host on the viewer's port."""
        if self.viewer_origin is not None:
            return self.viewer_origin
        port = getattr(scope["app"].state, "viewer_port", None)
        if not port:
            return None
        host = next((v.decode("latin-1") for k, v in scope["headers"] if k == b"host"), "")
        name, _port = split_host(host)
        if not name:
            return None
        return csp_source(name, port) or f"*:{port}"  # a page opened by its IPv6 address: that port on any host
