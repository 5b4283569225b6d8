"""/api/designs: design and analysis only (eigenvalues, slowest modes, ||H||_inf, lifted map), synchronous."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from ilcrc.engine import EngineError, analyse

from ..schemas import DesignRequest
from ..specs import engine_error, validated_spec

__all__ = ["router"]

router = APIRouter(prefix="/designs", tags=["designs"])


@router.post("")
def design(body: DesignRequest) -> dict[str, Any]:
    """The engine's `analyse` report for the spec (422 if the spec or the design is impossible)."""
    spec = validated_spec(body.spec)
    try:
        return analyse(spec)
    except EngineError as exc:
        raise engine_error(exc) from None
