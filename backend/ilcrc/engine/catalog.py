"""What a user interface needs to build its forms: the choices and their labels, the variants, their parameters,
defaults and limits, the lab conditions, the classical families and the rig effects (served as /api/schemes, so
that the dashboard holds no copy of any of them)."""

from __future__ import annotations

from itertools import product
from typing import Any

from .baselines import registered as registered_families
from .defaults import LAB_CONDITIONS, LAB_TEXT, VARIANTS, default_observer, variant_of
from .rig.effect import registered as registered_effects
from .scheme import CHOICES
from .spec import LIMITS, Scheme
from .structures import OBSERVER_WEIGHTS, registered, structure_of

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
    """The choices the registered structures offer (with their labels) and the combinations none takes, the seven
    variants with defaults, the parameters with their meaning, the limits, the lab conditions, the families, the
    rig effects, and the defaults of every field a spec may leave out (the weights by scheme key)."""
    structures = registered()
    modes = sorted({s.mode for s in structures})
    models = sorted({s.models for s in structures})
    paths = list(dict.fromkeys(path for s in structures for path in s.error_paths))
    offered = {(s.mode, s.models, path) for s in structures for path in s.error_paths}
    return {
        "choices": {"mode": modes, "models": models, "error_path": paths},
        "labels": CHOICES,
        "impossible": [
            {"mode": mode, "models": count, "error_path": path}
            for mode, count, path in product(modes, models, paths)
            if (mode, count, path) not in offered
        ],
        "variants": [
            {
                "key": v.scheme.key,
                "scheme": v.scheme.model_dump(),
                "section": v.section,
                "figure": v.figure,
                "title": v.title,
                "weights": v.weights.model_dump(),
                "observer": v.observer.model_dump(),
                "uses_observer": [
                    k for k in OBSERVER_WEIGHTS if k in structure_of(v.scheme.mode, v.scheme.models).observer_weights
                ],
            }
            for v in VARIANTS
        ],
        "parameters": {
            name: {"description": text, "min_exclusive": 0.0, "scale": "log"} for name, text in _PARAMETERS.items()
        },
        "families": _families(),
        "limits": dict(LIMITS),
        "rig": {
            effect.name: {
                "label": effect.label,
                "description": " ".join((effect.model.__doc__ or "").split()),
                "defaults": effect.model().model_dump(),
            }
            for effect in registered_effects()
        },
        "lab_conditions": {"spec": LAB_CONDITIONS, "text": LAB_TEXT},
        "defaults": {
            "weights": _default_weights(offered),
            "observer": {scheme.key: default_observer(scheme).model_dump() for scheme in _schemes(offered)},
            "trials": 200,
            "axes": ["x", "y", "z"],
            "noise": {"std": 0.0, "seed": 0},
            "true_plant": {"gain": 1.0, "pole_scale": 0.0},
        },
    }


def _schemes(offered: set[tuple[str, int, str]]) -> list[Scheme]:
    return [
        Scheme.model_validate({"mode": mode, "models": models, "error_path": path})
        for mode, models, path in sorted(offered)
    ]


def _default_weights(offered: set[tuple[str, int, str]]) -> dict[str, Any]:
    """The weights a spec that gives none is designed with, by scheme key (the variant's: a scheme without a
    variant has none, and its spec must give them)."""
    out = {}
    for scheme in _schemes(offered):
        try:
            out[scheme.key] = variant_of(scheme).weights.model_dump()
        except KeyError:
            continue
    return out


def _families() -> list[dict[str, Any]]:
    """The registered classical families (docs/design.md, section 7; `baselines.family`): name, mode, title, and
    each parameter's default, type and meaning (from its parameter model)."""
    out = []
    for family in registered_families():
        params = {
            name: {
                "default": info.default,
                "integer": info.annotation is int,
                "optional": info.default is None or "None" in str(info.annotation),
                "description": info.description,
            }
            for name, info in family.learning.model_fields.items()
        }
        out.append({"family": family.name, "mode": family.mode, "title": family.title, "parameters": params})
    return out
