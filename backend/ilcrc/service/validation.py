"""A spec's validation at the API's edge: the engine's checks as FastAPI 422 errors naming the field, once
(`prepared`: the resolved problem a run hands to its worker), and a clone's overrides merged into a spec."""

from __future__ import annotations

import copy
from typing import Any

from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError

from ilcrc.engine import EngineError, RunProblem, RunSpec, prepare

__all__ = ["SPEC_LOC", "engine_error", "merged", "prepared", "validated_spec"]

SPEC_LOC = ("body", "spec")


def prepared(spec: dict[str, Any]) -> RunProblem:
    """The engine's resolved problem for `spec` (parsed and checked once, `engine.prepare`), which a run hands
    to its worker as it is; RequestValidationError (422) naming each bad field otherwise (only what needs a
    design is found when the run designs)."""
    try:
        return prepare(spec)
    except EngineError as exc:
        raise engine_error(exc) from None
    except ValidationError as exc:
        errors = [
            {"loc": [*SPEC_LOC, *err["loc"]], "msg": err["msg"], "type": err["type"]}
            for err in exc.errors(include_url=False)
        ]
        raise RequestValidationError(errors) from None


def validated_spec(spec: dict[str, Any]) -> RunSpec:
    """The validated RunSpec of `prepared(spec)`."""
    return prepared(spec).spec


def engine_error(exc: EngineError) -> RequestValidationError:
    """An engine SpecError/DesignError in the same 422 form, `loc` from its dotted field."""
    field = [part for part in exc.field.split(".") if part]
    kind = type(exc).__name__
    return RequestValidationError([{"loc": [*SPEC_LOC, *field], "msg": exc.message, "type": kind}])


def merged(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """`base` with `overrides` merged in, dicts recursively (a value of None removes the key)."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
