"""LQR design of a scheme: its inputs checked, its weights built, its structure's design called.

The structures (Sections 3.1, 3.2, 4.1, 4.2; docs/design.md, section 3) live in `structures`; every design
ends in a `controller.Design`.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg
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

_SMALL_IM = 1e-8
"""A failed design whose internal-model weight is at most this fraction of the plant's or the input's is said to
fail by that ratio: the LQR then moves the internal model's poles off |z| = 1 by about its square root times a
plant factor (4e-7 on the gantry for RC), which at 1e-12 is rounding."""
_ON_PERIOD = 1e-8
"""A plant zero z is on z^N = 1 when |z^N - 1| is within this times N (the first-order effect of a perturbation)."""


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
    weighting = _weighting(diagonals)
    lqr = _lqr(solver, weighting, diagonals["weights.q1"].size, plant, n_samples, harmonics)
    return structure.design(scheme, plant, n_samples, weighting, lqr, harmonics=harmonics)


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


def _lqr(
    solver: Solver, weighting: Weighting, im_states: int, plant: Plant, n_samples: int, harmonics: int | None
) -> Lqr:
    """`solver` with its RiccatiError turned into the DesignError of the equation named `what`, with the likely
    cause: a plant zero on z^N = 1 (it makes that mode of the internal model unstabilisable), else a weight on the
    internal model so small beside the others that the LQR leaves its poles at |z| = 1 to rounding, else the
    general question."""

    def lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, what: str) -> LqrSolution:
        try:
            return solver(a, b, q, r)
        except RiccatiError as exc:
            failed = f"{what} cannot be designed ({exc.message})"
        names = ("weights", "q1", "q2", "r") if q is weighting["q"] else ("observer", "qo1", "qo2", "ro")
        ratios = _im_weight_ratios(q, r, im_states) if q.shape[0] > plant.n else ()
        small = {name: value for name, value in zip(names[2:], ratios, strict=False) if value <= _SMALL_IM}
        zeros = _zeros_on_period(plant, n_samples, harmonics)
        if zeros:
            raise DesignError(
                "plant",
                f"{failed}: the plant has a zero at z = {', '.join(f'{z:.6g}' for z in zeros)}, a pole of the internal "
                "model (z^N = 1), so that mode of the internal model can be neither stabilised nor seen",
            )
        if small:
            said = " and ".join(f"{names[1]}/{name} = {value:.0e}" for name, value in small.items())
            raise DesignError(
                f"{names[0]}.{names[1]}",
                f"{failed}: {said}. A weight on the internal model this small beside the others leaves its poles "
                f"at |z| = 1 to rounding (the LQR moves them in by about the square root of that ratio), where no "
                f"solver can tell a Schur loop from one on the circle; raise {names[1]} or lower {', '.join(small)}",
            )
        raise DesignError(
            "scheme",
            f"{failed}; is the pair stabilisable/detectable? "
            "A plant zero or pole on z^N = 1 blocks the internal model.",
        )

    return lqr


def _im_weight_ratios(q: np.ndarray, r: np.ndarray, im_states: int) -> tuple[float, float]:
    """The smallest weight on the internal model's states (the first `im_states` of q) over the largest on the
    plant's states, and over the largest input weight."""
    q1 = float(np.min(np.diag(q)[:im_states]))
    return q1 / float(np.max(np.diag(q)[im_states:])), q1 / float(np.max(np.diag(r)))


def _zeros_on_period(plant: Plant, n_samples: int, harmonics: int | None) -> list[complex]:
    """The plant's transmission zeros (square plants: the finite generalized eigenvalues of the Rosenbrock pencil)
    that are poles of the internal model: z^N = 1, at a kept harmonic for a band-limited model."""
    if plant.p != plant.m:
        return []
    n = plant.n
    pencil = np.block([[plant.a, plant.b], [plant.c, plant.d]])
    mass = np.zeros_like(pencil)
    mass[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        zeros = linalg.eigvals(pencil, mass)
    zeros = zeros[np.isfinite(zeros)]
    on = np.abs(zeros**n_samples - 1.0) <= _ON_PERIOD * n_samples
    if harmonics is not None:
        k = np.round(np.angle(zeros) * n_samples / (2 * np.pi)).astype(int) % n_samples
        on &= np.minimum(k, n_samples - k) <= harmonics
    return [complex(z) for z in zeros[on] if z.imag >= 0]
