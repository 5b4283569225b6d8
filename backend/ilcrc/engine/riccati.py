"""Discrete algebraic Riccati equations and LQR gains, with the answer checked.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q, K = (R + B^T X B)^-1 B^T X A, A - B K Schur.

The augmented designs (a delay line plus plant coupling) are solved from their closed-loop poles
(`spectral_riccati`, O(N^2) and one dense solve). What that does not take, or where its answer misses the
tolerance, goes to the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin, 2005): first with its
early doublings kept sparse + low rank (`structured_riccati`), then dense; `scipy.linalg.solve_discrete_are`
is the last resort. The relative residual is always checked and a bad answer raises.

Solutions are remembered (`solutions`): a user tuning q1, q2, r re-solves only the state-feedback equation,
while the estimator's, which those weights do not touch, is reused.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from . import solutions, spectral_riccati, structured_riccati
from .dare import gain as _gain
from .dare import residual as dare_residual

__all__ = ["dlqr", "LqrSolution", "RiccatiError", "RESIDUAL_TOL", "scipy_only"]

RESIDUAL_TOL = 1e-10
"""Largest accepted relative DARE residual ||res||_F / max(1, ||X||_F)."""

_SDA_MAX_ITER = 80
_SCIPY_ONLY: ContextVar[bool] = ContextVar("scipy_only", default=False)


@contextmanager
def scipy_only() -> Iterator[None]:
    """Within this block dlqr is `scipy.linalg.solve_discrete_are` plus the gain, its answer taken as it
    is (no residual, no Schur check: what a user of scipy would do): the baseline of `ilcrc bench`, timed
    through the same design code."""
    token = _SCIPY_ONLY.set(True)
    try:
        yield
    finally:
        _SCIPY_ONLY.reset(token)


class RiccatiError(ValueError):
    """No stabilising DARE solution could be found (pair not stabilisable or not detectable)."""


@dataclass(frozen=True)
class LqrSolution:
    """Gain k (p x n), DARE solution x (n x n), its relative residual, the solver used, and the closed loop's
    eigenvalues where the solver found them (`spectral_riccati`; None otherwise)."""

    k: np.ndarray
    x: np.ndarray
    residual: float
    solver: str
    poles: np.ndarray | None = None


def dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> LqrSolution:
    """Stabilising LQR gain K = (R + B^T X B)^-1 B^T X A of the DARE solution X (X read-only).

    a : (n, n), b : (n, p), q : (n, n) symmetric PSD, r : (p, p) symmetric PD.
    Raises RiccatiError when neither solver returns a stabilising solution within RESIDUAL_TOL.
    """
    baseline = _SCIPY_ONLY.get()
    if baseline:
        return _solve(a, b, q, r, baseline)
    name = solutions.key(a, b, q, r)
    known = solutions.load(name)
    if known is not None and known["x"].shape == a.shape:
        x, residual = known["x"], _checked(a, b, q, r, known["x"])
        if residual <= RESIDUAL_TOL:  # checked like a fresh answer: it may have come from a file
            poles = known.get("poles")
            return LqrSolution(k=_gain(a, b, r, x), x=x, residual=residual, solver=str(known["solver"]), poles=poles)
    solution = _solve(a, b, q, r, baseline)
    fields = {"x": solution.x, "solver": np.array(solution.solver)}
    solutions.save(name, fields if solution.poles is None else fields | {"poles": solution.poles})
    return solution


def _solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, baseline: bool) -> LqrSolution:
    x, certified, poles, solver, residual = None, False, None, "scipy", np.inf
    for name, attempt in () if baseline else _SOLVERS:
        x, certified, poles = attempt(a, b, q, r)
        residual = _checked(a, b, q, r, x)
        if residual <= RESIDUAL_TOL:
            solver = name
            break
    if not residual <= RESIDUAL_TOL:
        certified, poles = False, None
        try:
            x = linalg.solve_discrete_are(a, b, q, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise RiccatiError(f"no stabilising Riccati solution: {exc}") from None
        residual = np.nan if baseline else _checked(a, b, q, r, x)
    x = 0.5 * (x + x.T)
    if not baseline and not (np.isfinite(residual) and residual <= RESIDUAL_TOL):
        raise RiccatiError(f"Riccati residual {residual:.2e} exceeds {RESIDUAL_TOL:.0e}")
    k = _gain(a, b, r, x)
    if not (certified or baseline):
        radius = float(np.max(np.abs(np.linalg.eigvals(a - b @ k))))
        if not radius < 1.0:
            raise RiccatiError(f"LQR closed loop is not Schur (spectral radius {radius:.12f})")
    return LqrSolution(k=k, x=x, residual=residual, solver=solver, poles=poles)


def _checked(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray | None) -> float:
    """Residual of the symmetrised x (what dlqr returns), inf for no answer."""
    if x is None:
        return np.inf
    residual = dare_residual(a, b, q, r, 0.5 * (x + x.T))
    return residual if np.isfinite(residual) else np.inf


def _sda(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, bool]:
    """Dense SDA from A_0 = A, G_0 = B R^-1 B^T, H_0 = Q; returns (H, certified)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return structured_riccati.dense_doublings(
            a.copy(), b @ np.linalg.solve(r, b.T), q.copy(), max(1.0, float(np.linalg.norm(a))), _SDA_MAX_ITER
        )


Attempt = tuple[np.ndarray | None, bool, np.ndarray | None]
"""(X or None, certified, closed-loop poles or None) from one solver."""


def _structured(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> Attempt:
    if not structured_riccati.worth_trying(a):
        return None, False, None
    return *structured_riccati.structured_sda(a, b, q, r), None


def _dense(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> Attempt:
    return *_sda(a, b, q, r), None


_SOLVERS: tuple[tuple[str, Callable[..., Attempt]], ...] = (
    ("spectral", spectral_riccati.solve),
    ("sda-structured", _structured),
    ("sda", _dense),
)
"""Tried in turn until one's answer has a residual within RESIDUAL_TOL; the first two return None at once
for a system without their structure."""
