"""/api/designs/preview: what the launch panel's spec predicts before it runs (`engine.preview`).

Cheap and bounded: one design (no lifted map, no eigen-decomposition beyond the LQR's poles) and, when
N x trials x axes is within the engine's budget, the simulated MSE per trial. It runs in a pool of its own
(`preview_concurrency` worker slots, default 1), so a typing user never holds up `POST /api/designs` or the
runs, and a request beyond the slots is refused at once with 429 instead of queueing.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from ilcrc.engine import EngineError

from ..schemas import DesignRequest
from ..validation import engine_error, validated_spec

__all__ = ["router"]

router = APIRouter(prefix="/designs", tags=["designs"])


@router.post("/preview")
async def preview(body: DesignRequest, request: Request) -> dict[str, Any]:
    """Per axis the w_minus rule beside the computed poles, the slowest learning mode and ||H||_inf; the
    predicted MSE per trial when cheap (422 if the spec or the design is impossible, 429 while busy)."""
    validated_spec(body.spec)
    try:
        return await request.app.state.previews.preview(body.spec)
    except EngineError as exc:
        raise engine_error(exc) from None
