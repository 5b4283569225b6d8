"""`dlqr`: the stabilising DARE solution and LQR gain, by the first method whose answer checks out.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q, K = (R + B^T X B)^-1 B^T X A, A - B K Schur.

The methods (`METHODS`) are tried in turn: the closed-loop poles of a delay-line system (`spectral`, O(N^2)
and one dense solve), then the SDA with its early doublings kept sparse + low rank (`structured`), then the
dense SDA (`doubling`); `scipy.linalg.solve_discrete_are` is the last resort. The relative residual is always
checked and a bad answer raises.

Solutions are remembered (`solutions`): a user tuning q1, q2, r re-solves only the state-feedback equation,
while the estimator's, which those weights do not touch, is reused.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from . import doubling, solutions, spectral, structured
from .dare import Attempt, gain, residual
from .limits import RESIDUAL_TOL

__all__ = ["METHODS", "LqrSolution", "Method", "RiccatiError", "Solver", "dlqr", "scipy_dlqr"]


class RiccatiError(ValueError):
    """No stabilising DARE solution could be found (pair not stabilisable or not detectable)."""


@dataclass(frozen=True)
class LqrSolution:
    """Gain k (p x n), DARE solution x (n x n), its relative residual, the method used, and the closed loop's
    eigenvalues where the method found them (`spectral`; None otherwise)."""

    k: np.ndarray
    x: np.ndarray
    residual: float
    solver: str
    poles: np.ndarray | None = None


Solver = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], LqrSolution]
"""What a design calls for each Riccati equation: `dlqr`, or `scipy_dlqr` for the benchmark's baseline."""


@dataclass(frozen=True)
class Method:
    """A named way to solve the DARE; it returns no X for a system without its structure."""

    name: str
    solve: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], Attempt]


METHODS: tuple[Method, ...] = (
    Method("spectral", spectral.solve),
    Method("sda-structured", structured.solve),
    Method("sda", doubling.solve),
)
"""Tried in turn until one's answer has a residual within RESIDUAL_TOL."""


def dlqr(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, *, methods: tuple[Method, ...] = METHODS
) -> LqrSolution:
    """Stabilising LQR gain K = (R + B^T X B)^-1 B^T X A of the DARE solution X (X read-only).

    a : (n, n), b : (n, p), q : (n, n) symmetric PSD, r : (p, p) symmetric PD. `methods` are tried in turn
    (a remembered solution is used whichever they are: `solutions.forget()` first to time or test one).
    Raises RiccatiError when no method returns a stabilising solution within RESIDUAL_TOL.
    """
    name = solutions.key(a, b, q, r)
    known = solutions.load(name)
    if known is not None and known["x"].shape == a.shape:
        x, res = known["x"], _checked(a, b, q, r, known["x"])[0]
        if res <= RESIDUAL_TOL:  # checked like a fresh answer: it may have come from a file
            poles = known.get("poles")
            return LqrSolution(k=gain(a, b, r, x), x=x, residual=res, solver=str(known["solver"]), poles=poles)
    solution = _solve(a, b, q, r, methods)
    fields = {"x": solution.x, "solver": np.array(solution.solver)}
    solutions.save(name, fields if solution.poles is None else fields | {"poles": solution.poles})
    return solution


def scipy_dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> LqrSolution:
    """`scipy.linalg.solve_discrete_are` plus the gain, its answer taken as it is (no residual, no Schur
    check, nothing remembered: what a user of scipy would do): the baseline of the engine benchmark, timed
    through the same design code (`design(..., solver=scipy_dlqr)`)."""
    x = _scipy(a, b, q, r)
    x = 0.5 * (x + x.T)
    return LqrSolution(k=gain(a, b, r, x), x=x, residual=np.nan, solver="scipy")


def _solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, methods: tuple[Method, ...]) -> LqrSolution:
    x, certified, poles, solver, res = None, False, None, "scipy", np.inf
    for method in methods:
        x, certified, poles = method.solve(a, b, q, r)
        res, x = _checked(a, b, q, r, x)
        if res <= RESIDUAL_TOL:
            solver = method.name
            break
    if x is None or not res <= RESIDUAL_TOL:  # (no x means an infinite residual)
        certified, poles = False, None
        res, x = _checked(a, b, q, r, _scipy(a, b, q, r))
    if x is None or not (np.isfinite(res) and res <= RESIDUAL_TOL):
        raise RiccatiError(f"Riccati residual {res:.2e} exceeds {RESIDUAL_TOL:.0e}")
    k = gain(a, b, r, x)
    if not certified:
        radius = float(np.max(np.abs(np.linalg.eigvals(a - b @ k))))
        if not radius < 1.0:
            raise RiccatiError(f"LQR closed loop is not Schur (spectral radius {radius:.12f})")
    return LqrSolution(k=k, x=x, residual=res, solver=solver, poles=poles)


def _scipy(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    try:
        return np.asarray(linalg.solve_discrete_are(a, b, q, r))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise RiccatiError(f"no stabilising Riccati solution: {exc}") from None


def _checked(
    a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray | None
) -> tuple[float, np.ndarray | None]:
    """(residual, x symmetrised): what dlqr returns and its residual (inf for no answer)."""
    if x is None:
        return np.inf, None
    if not np.array_equal(x, x.T):  # (a method's own answer usually is symmetric already: no copy then)
        x = 0.5 * (x + x.T)
    res = residual(a, b, q, r, x)
    return (res if np.isfinite(res) else np.inf), x
