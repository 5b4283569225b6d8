"""/api/designs: design and analysis only (eigenvalues, slowest modes, ||H||_inf, lifted map).

The analysis runs in the service's analysis pool (a worker process), never on the event loop; beyond the
pool's limit the request is refused with 429.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from ilcrc.engine import EngineError

from ..schemas import DesignRequest
from ..validation import engine_error, validated_spec

__all__ = ["router"]

router = APIRouter(prefix="/designs", tags=["designs"])


@router.post("")
async def design(body: DesignRequest, request: Request) -> dict[str, Any]:
    """The engine's `analyse` report for the spec (422 if the spec or the design is impossible, 429 while
    the pool is full)."""
    validated_spec(body.spec)
    try:
        return await request.app.state.analyses.analyse(body.spec)
    except EngineError as exc:
        raise engine_error(exc) from None
