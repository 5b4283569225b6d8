"""The registry of controller structures: one object per structure, and everything else derives from it.

A structure (`base.Structure`) owns its design, its equivalent system H(z), its per-sample loop, its weight
sizes and what it can be asked for (the error paths it takes, the observer weights it reads). `Scheme`
validation, `design.design`, `design.weight_sizes`, `analysis.equivalent_h`, `stepper.Stepper`, `catalog`
and the tests' scheme lists all look it up here.

Adding a structure (a new controller structure of the internal-model family: a mode and a number of internal
models) is one new module with a `Structure` subclass and one entry in `BUILT_IN` below (with its import);
`register` / `unregister` do the same at run time (the tests register a toy structure). The tests' independent
simulation (`tests/engine/reference_sim.py`) then needs its equations. A classical baseline family is not a
structure: it is a `baselines.family.Family` record. The structures name a scheme by the leaf protocol
`scheme.Scheme`, not by `spec`: `spec` validates a Scheme against this registry, so it imports this package.

    ilc_two_models   Section 3.1      rc_two_models   Section 3.2
    rc_one_model     Section 4.1      ilc_one_model   Section 4.2
"""

from __future__ import annotations

from .base import OBSERVER_WEIGHTS, Lqr, Structure, Weighting
from .ilc_one_model import IlcOneModel
from .ilc_two_models import IlcTwoModels
from .rc_one_model import RcOneModel
from .rc_two_models import RcTwoModels

__all__ = [
    "BUILT_IN",
    "OBSERVER_WEIGHTS",
    "Lqr",
    "Structure",
    "Weighting",
    "register",
    "registered",
    "structure_of",
    "unregister",
]

BUILT_IN: tuple[Structure, ...] = (IlcTwoModels(), RcTwoModels(), RcOneModel(), IlcOneModel())
"""The paper's four structures, in its order."""

_REGISTRY: dict[tuple[str, int], Structure] = {}


def register(structure: Structure) -> None:
    """Make `structure` designable under its (mode, models); ValueError if that key is taken."""
    if structure.key in _REGISTRY:
        raise ValueError(f"a structure is already registered for mode {structure.mode!r}, models {structure.models}")
    _REGISTRY[structure.key] = structure


def unregister(mode: str, models: int) -> None:
    """Remove the structure registered under (mode, models)."""
    del _REGISTRY[(mode, models)]


def registered() -> tuple[Structure, ...]:
    """Every registered structure, in registration order."""
    return tuple(_REGISTRY.values())


def structure_of(mode: str, models: int) -> Structure:
    """The structure registered under (mode, models); KeyError if there is none."""
    return _REGISTRY[(mode, models)]


for _structure in BUILT_IN:
    register(_structure)
