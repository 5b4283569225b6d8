"""The seven variants of the paper (Figures 15-21) and their documented default weights.

How the defaults were chosen: `scripts/choose_weights.py` sweeps q1 and q2 (r = 1) on the gantry and
keeps, per variant, the weights with the lowest MSE at trial 200 in "lab conditions" (30 % gain
mismatch, 10 um noise) among those that learn on the nominal plant; docs/weights.md has the table.
Observer weights stay at 1.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import SpecError
from .spec import ErrorPath, ObserverWeights, Scheme, Weights

__all__ = [
    "LAB_CONDITIONS",
    "LAB_TEXT",
    "VARIANTS",
    "Variant",
    "default_observer",
    "default_weights",
    "variant_of",
]

LAB_CONDITIONS = {"true_plant": {"gain": 1.3, "pole_scale": 0.0}, "noise": {"std": 1e-5, "seed": 1}}
"""Spec fields of "lab conditions": a true plant with 30 % more gain than the model, 10 um noise."""
LAB_TEXT = "30 % gain error, 10 µm noise"
"""LAB_CONDITIONS in words (`catalog`)."""


@dataclass(frozen=True)
class Variant:
    """One controller of the paper: its scheme, section, figure and default weights."""

    scheme: Scheme
    section: str
    figure: int
    title: str
    weights: Weights
    observer: ObserverWeights


def _variant(
    mode: str,
    models: int,
    error_path: ErrorPath,
    section: str,
    figure: int,
    title: str,
    q1: float,
    q2: float,
    r: float,
    qo1: float = 1.0,
    qo2: float = 1.0,
    ro: float = 1.0,
) -> Variant:
    return Variant(
        Scheme(mode=mode, models=models, error_path=error_path),
        section,
        figure,
        title,
        Weights(q1=q1, q2=q2, r=r),
        ObserverWeights(qo1=qo1, qo2=qo2, ro=ro),
    )


VARIANTS: tuple[Variant, ...] = (
    _variant("ilc", 2, "current", "3.1", 15, "ILC, two models, current-error feedback", 0.1, 0.01, 1.0),
    _variant("ilc", 2, "previous", "3.1", 16, "ILC, two models, previous-error feedforward", 10.0, 0.01, 1.0),
    _variant("rc", 2, "current", "3.2", 17, "RC, two models, current-error feedback", 1000.0, 0.01, 1.0),
    _variant("rc", 2, "previous", "3.2", 18, "RC, two models, previous-error feedforward", 1000.0, 0.01, 1.0),
    _variant("rc", 1, "current", "4.1", 19, "RC, one model, explicit current-error loop", 10.0, 0.01, 1.0),
    _variant("ilc", 1, "current", "4.2", 20, "ILC, one model, current-error feedback", 10.0, 0.01, 1.0),
    _variant("ilc", 1, "previous", "4.2", 21, "ILC, one model, previous-error feedforward", 10.0, 0.01, 1.0),
)


def variant_of(scheme: Scheme) -> Variant:
    """The paper variant with this scheme."""
    for variant in VARIANTS:
        if variant.scheme == scheme:
            return variant
    raise KeyError(scheme.key)


def default_weights(scheme: Scheme) -> Weights:
    """The paper variant's weights; SpecError for a structure that has no variant (weights must be given)."""
    try:
        return variant_of(scheme).weights
    except KeyError:
        raise SpecError("weights", f"{scheme.key} is no variant of the paper and has no default weights") from None


def default_observer(scheme: Scheme) -> ObserverWeights:
    """The paper variant's observer weights; all 1 for a structure that has no variant."""
    return next((v.observer for v in VARIANTS if v.scheme == scheme), ObserverWeights())
