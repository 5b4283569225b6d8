"""What a user interface needs to build its forms: the variants, their parameters, defaults and limits."""

from __future__ import annotations

from typing import Any

from .defaults import VARIANTS
from .spec import LIMITS

__all__ = ["catalog"]

_PARAMETERS = {
    "q1": "weight on the internal-model states, Q1 = q1 I (cost (32))",
    "q2": "weight on the plant states, Q2 = q2 I",
    "r": "weight on the input, R = r I",
    "qo1": "observer weight on internal-model states (dual LQR)",
    "qo2": "observer weight on plant states (dual LQR)",
    "ro": "observer weight on the outputs (dual LQR)",
}


def catalog() -> dict[str, Any]:
    """The seven variants with defaults, the parameters with their meaning, and the limits."""
    return {
        "choices": {"mode": ["ilc", "rc"], "models": [1, 2], "error_path": ["current", "previous"]},
        "impossible": [{"mode": "rc", "models": 1, "error_path": "previous"}],
        "variants": [
            {
                "key": v.scheme.key,
                "scheme": v.scheme.model_dump(),
                "section": v.section,
                "figure": v.figure,
                "title": v.title,
                "weights": v.weights.model_dump(),
                "observer": v.observer.model_dump(),
                "uses_observer": [k for k in ("qo1", "qo2", "ro") if _uses(v.scheme.key, k)],
            }
            for v in VARIANTS
        ],
        "parameters": {
            name: {"description": text, "min_exclusive": 0.0, "scale": "log"} for name, text in _PARAMETERS.items()
        },
        "limits": dict(LIMITS),
        "defaults": {"trials": 200, "axes": ["x", "y", "z"], "noise": {"std": 0.0, "seed": 0},
                     "true_plant": {"gain": 1.0, "pole_scale": 0.0}},
    }


def _uses(key: str, weight: str) -> bool:
    """Which observer weights a variant's design reads (Section 4.2 has no separate observer)."""
    if key.startswith("ilc-1"):
        return False
    if key.startswith("rc-1"):
        return weight in ("qo2", "ro")
    return True
