"""A run's condition: what its controllers met beside the design (the rig effects, the true plant, the
measurement noise), as one readable label such as "friction + saturation (limit 8), gain 1.3".

Seeds are left out: two draws of the same effects are one condition. An effect's parameters are named only
where the spec sets them off the engine's defaults, each effect by its label (`engine.catalog()["rig"]`: "extra
delay"); per-axis overrides are named by their axis ("X: gain 1.3"). Nothing added reads "design model". The
label is stored with the run (`runs.condition`, written once when the run is made) so that the runs can be
filtered, grouped and sorted by it in SQL; the dashboard shows it as stored.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from ilcrc.engine import catalog

__all__ = ["DESIGN_MODEL", "MAX_LENGTH", "condition_of", "exact"]

DESIGN_MODEL = "design model"
MAX_LENGTH = 300
"""Characters kept of a label (the column's width); a longer one is cut with an ellipsis."""


@cache
def _rig_effects() -> dict[str, dict[str, Any]]:
    """Each rig effect's label and defaults, as the engine's catalog gives them."""
    return {
        name: {"label": meta["label"].lower(), "defaults": meta["defaults"]} for name, meta in catalog()["rig"].items()
    }


def exact(value: Any) -> str:
    """A value as typed: every significant digit (631, not 6.3e2), powers of ten as 1e-5, integers bare."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return str(value)  # a noise of 1e307 m reads "inf µm": past a float in µm
    if value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
        mantissa, exponent = f"{value:.11e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    text = f"{value:.12g}"
    return text[:-2] if text.endswith(".0") else text


def _dict(value: Any) -> dict[str, Any]:
    """`value` if it is a mapping, else empty (a study stores the spec of a run the engine refused as given)."""
    return value if isinstance(value, dict) else {}


def _rig_text(rig: Any) -> str:
    """ "friction + saturation (limit 8)": the effects that are on, each with what it sets off default."""
    parts = []
    for name, params in _dict(rig).items():
        if name == "seed" or params is None:
            continue
        effect = _rig_effects().get(name, {"label": name.replace("_", " "), "defaults": {}})
        own = [(k, v) for k, v in _dict(params).items() if effect["defaults"].get(k) != v]
        label = effect["label"]
        settings = ", ".join(k.replace("_", " ") + " " + exact(v) for k, v in own)
        parts.append(f"{label} ({settings})" if own else label)
    return " + ".join(parts)


def _lab_text(true_plant: Any, noise: Any) -> list[str]:
    """The true plant and noise parts: "gain 1.3", "pole shift 0.1", "noise 10 µm"."""
    out = []
    gain, pole_scale, std = _dict(true_plant).get("gain"), _dict(true_plant).get("pole_scale"), _dict(noise).get("std")
    if gain is not None and gain != 1:
        out.append(f"gain {exact(gain)}")
    if pole_scale:
        out.append(f"pole shift {exact(pole_scale)}")
    if isinstance(std, int | float) and std:
        out.append(f"noise {exact(float(f'{std * 1e6:.6g}'))} µm")
    elif std:
        out.append(f"noise {exact(std)}")
    return out


def condition_of(spec: dict[str, Any]) -> str:
    """The condition label of a run's spec ("design model" when nothing is added)."""
    parts = [_rig_text(spec.get("rig")), *_lab_text(spec.get("true_plant"), spec.get("noise"))]
    for axis, own in _dict(spec.get("axes")).items():
        own = _dict(own)
        mine = [_rig_text(own.get("rig")), *_lab_text(own.get("true_plant"), own.get("noise"))]
        if any(mine):
            parts.append(f"{str(axis).upper()}: {', '.join(p for p in mine if p)}")
    label = ", ".join(p for p in parts if p) or DESIGN_MODEL
    return label if len(label) <= MAX_LENGTH else f"{label[: MAX_LENGTH - 1]}…"
