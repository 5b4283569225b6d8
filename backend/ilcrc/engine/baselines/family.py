"""What a classical baseline family is: one record, which the spec, the catalog and `run_baseline` all read.

A family names its mode, its title, its parameter model (a `learning.LearningSpec` whose fields carry their
meaning as descriptions) and its builder, which designs it for a plant over N samples into one of the two
laws `run_baseline` simulates:

    LiftedLaw  lifted ILC, u_{k+1} = Q (u_k + L e_k) on the plant's lifted G (`lifted_ilc`), reset every trial
    LoopLaw    a linear controller from e to u run without reset, period after period (the plug-in RC)

Adding a family is one module with its record and one `register` line (`families` has the built-in six; the
tests register a toy one and unregister it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..controller import Controller
from ..plants import Plant
from .learning import LearningSpec
from .lifted_ilc import LiftedPlant

__all__ = ["Family", "LiftedLaw", "LoopLaw", "family_of", "register", "registered", "unregister"]


@dataclass(frozen=True)
class LiftedLaw:
    """A lifted ILC family's design: L on the learnable block of G, Q (None: no Q-filter), and `condition`
    (rho and 2-norm of the map the family iterates, whether it converges, `laws.condition`)."""

    lifted: LiftedPlant
    learn: np.ndarray
    q: np.ndarray | None
    condition: dict[str, Any]


@dataclass(frozen=True)
class LoopLaw:
    """A family run as a linear controller from e to u without reset, with its convergence `condition`."""

    controller: Controller
    condition: dict[str, Any]


Builder = Callable[[Plant, int, Any], LiftedLaw | LoopLaw]
"""build(plant, n_samples, learning): the family's design for the design model over N samples."""
Check = Callable[[Plant, int, Any], None]
"""check(plant, n_samples, learning): DesignError naming the field for parameters this plant and N refuse."""


@dataclass(frozen=True)
class Family:
    """A classical family: `"scheme": {"family": name}`, its parameters in `"learning"` (`learning` validates
    them; its fields' descriptions are what the dashboard shows), and its design (`build`, after `check`)."""

    name: str
    mode: Literal["ilc", "rc"]
    title: str
    learning: type[LearningSpec]
    build: Builder
    check: Check | None = None


_REGISTRY: dict[str, Family] = {}


def register(family: Family) -> None:
    """Make `family` a scheme a spec may name; ValueError if its name is taken."""
    if family.name in _REGISTRY or family.name == "internal-model":
        raise ValueError(f"a family named {family.name!r} is registered already")
    _REGISTRY[family.name] = family


def unregister(name: str) -> None:
    """Remove the family registered as `name`."""
    del _REGISTRY[name]


def registered() -> tuple[Family, ...]:
    """Every registered family, in registration order (the order the dashboard and `reproduce` show them)."""
    return tuple(_REGISTRY.values())


def family_of(name: str) -> Family:
    """The family registered as `name`; KeyError if there is none."""
    return _REGISTRY[name]
