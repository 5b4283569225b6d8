"""LQR design of a scheme: its inputs checked, its weights built, its structure's design called.

The structures (Sections 3.1, 3.2, 4.1, 4.2; docs/design.md, section 3) live in `structures`; every design
ends in a `controller.Design`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import block_diag

from .controller import Design
from .errors import DesignError
from .internal_model import max_harmonics
from .plants import Plant
from .riccati import LqrSolution, RiccatiError, Solver, dlqr
from .spec import ObserverWeights, Scheme, Weights
from .structures import Lqr, Weighting, structure_of

__all__ = ["Diagonals", "check_inputs", "design", "design_checked", "weight_sizes"]

Diagonals = dict[str, np.ndarray]
"""The diagonal of each LQR weight matrix by field ("weights.q1", ..., "observer.ro"), its length checked against
the design's `weight_sizes`: what `check_inputs` returns and `design_checked` builds the weighting from."""


def design(
    scheme: Scheme,
    plant: Plant,
    n_samples: int,
    weights: Weights,
    observer: ObserverWeights,
    *,
    solver: Solver = dlqr,
    harmonics: int | None = None,
) -> Design:
    """Design `scheme` for `plant` with N = n_samples, every Riccati equation solved by `solver` (the
    benchmark passes `riccati.scipy_dlqr`), the band-limited internal model when `harmonics` is given; raises
    DesignError when it cannot be done. Its inputs are checked first (`check_inputs`); a resolved problem's
    were checked by `problem.resolve`, and `design_checked` takes them as they are."""
    diagonals = check_inputs(scheme, plant, n_samples, weights, observer, harmonics=harmonics)
    return design_checked(scheme, plant, n_samples, diagonals, solver=solver, harmonics=harmonics)


def design_checked(
    scheme: Scheme,
    plant: Plant,
    n_samples: int,
    diagonals: Diagonals,
    *,
    solver: Solver = dlqr,
    harmonics: int | None = None,
) -> Design:
    """`design` of inputs that `check_inputs` passed, from the diagonals it returned: nothing is checked again."""
    structure = structure_of(scheme.mode, scheme.models)
    return structure.design(scheme, plant, n_samples, _weighting(diagonals), _lqr(solver), harmonics=harmonics)


def check_inputs(
    scheme: Scheme,
    plant: Plant,
    n_samples: int,
    weights: Weights,
    observer: ObserverWeights,
    *,
    harmonics: int | None = None,
) -> Diagonals:
    """The design's checks that need no Riccati equation (microseconds): channel counts, weight list
    lengths and the band-limited model's harmonics; DesignError names the field ("plant", "weights.q1", ...).
    Returns the weights' diagonals: q for a scalar q, the list itself for a list."""
    if plant.p < plant.m:
        raise DesignError("plant", f"needs p >= m inputs (eq. (9)), got p = {plant.p}, m = {plant.m}")
    structure_of(scheme.mode, scheme.models).check(plant)
    if harmonics is not None and harmonics > max_harmonics(n_samples):
        raise DesignError(
            "internal_model.harmonics",
            f"{harmonics} harmonics of a period of N = {n_samples} samples: at most {max_harmonics(n_samples)} "
            "lie below the Nyquist frequency",
        )
    diagonals = {}
    for name, size in weight_sizes(scheme, plant, n_samples, harmonics).items():
        value = _weight(weights, observer, name)
        if isinstance(value, list) and len(value) != size:
            raise DesignError(name, f"has {len(value)} entries; this design needs 1 or {size}")
        diagonals[name] = np.asarray(value, dtype=float) if isinstance(value, list) else np.full(size, value)
    return diagonals


def weight_sizes(scheme: Scheme, plant: Plant, n_samples: int, harmonics: int | None = None) -> dict[str, int]:
    """The entries each weight list must have (`structures.Structure.weight_sizes`)."""
    structure = structure_of(scheme.mode, scheme.models)
    if harmonics is None:
        return structure.weight_sizes(plant, n_samples)
    return structure.weight_sizes(plant, n_samples, harmonics)


def _weight(weights: Weights, observer: ObserverWeights, name: str) -> float | list[float]:
    group, field_name = name.split(".")
    value: float | list[float] = getattr(weights if group == "weights" else observer, field_name)
    return value


def _weighting(diagonals: Diagonals) -> Weighting:
    """The LQR weight matrices: q = diag(Q1, Q2) and r (cost (32)); qo and ro of the estimator, where
    there is one (Section 4.1's plant observer weighs the plant states alone)."""
    d = {name: np.diag(diagonal) for name, diagonal in diagonals.items()}
    out = {"q": block_diag(d["weights.q1"], d["weights.q2"]), "r": d["weights.r"]}
    if "observer.qo1" in d:
        out["qo"] = block_diag(d["observer.qo1"], d["observer.qo2"])
    elif "observer.qo2" in d:
        out["qo"] = d["observer.qo2"]
    if "observer.ro" in d:
        out["ro"] = d["observer.ro"]
    return out


def _lqr(solver: Solver) -> Lqr:
    """`solver` with its RiccatiError turned into the DesignError of the equation named `what`."""

    def lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, what: str) -> LqrSolution:
        try:
            return solver(a, b, q, r)
        except RiccatiError as exc:
            raise DesignError(
                "scheme",
                f"{what} cannot be designed ({exc}); is the pair stabilisable/detectable? "
                "A plant zero or pole on z^N = 1 blocks the internal model.",
            ) from None

    return lqr
