"""/api/schemes (what a UI builds its forms from) and /api/health.

Both are computed on the event loop (no database, microseconds): they never wait for a thread of the
pool that the database routes share, so health answers at once however busy the readers are.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, Response

from ilcrc.engine import catalog

from ...version import __version__
from ..deps import SettingsDep
from ..security import token_required

__all__ = ["router"]

router = APIRouter(tags=["meta"])


@router.get("/schemes", response_model=dict[str, Any])
async def schemes(request: Request, settings: SettingsDep) -> Response:
    """The engine's catalog (variants, parameters, defaults, limits) plus the service's own limits (encoded
    once: neither changes while the service runs, and every dashboard asks for it)."""
    body: bytes | None = getattr(request.app.state, "schemes_body", None)
    if body is None:
        body = bytes(JSONResponse(catalog() | {"server_limits": settings.server_limits()}).body)
        request.app.state.schemes_body = body
    return Response(body, media_type="application/json")


@router.get("/health")
async def health(request: Request) -> dict[str, Any]:
    """Liveness, the engine version, the 3D view's port (null when it is off) and public URL (null: the
    dashboard's host on that port), and whether mutating requests need the API token
    (`auth.token_required`; never the token)."""
    settings = request.app.state.settings
    viewer = {"port": request.app.state.viewer_port, "url": settings.viewer_url}
    return {
        "status": "ok",
        "engine_version": __version__,
        "viewer": viewer,
        "auth": {"token_required": token_required(settings)},
    }
