"""Discrete algebraic Riccati equations and LQR gains, with the answer checked.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q, K = (R + B^T X B)^-1 B^T X A, A - B K Schur.

Solved by the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin, 2005), which converges
quadratically at a rate set by the closed loop's slowest mode; `scipy.linalg.solve_discrete_are`
is the fallback. Large sparse systems (the augmented designs) first try `structured_riccati` (the same SDA,
its first doublings kept sparse + low rank), then the dense SDA, then scipy. The relative residual is always
checked and a bad answer raises.

Solutions are remembered (`solutions`): a user tuning q1, q2, r re-solves only the state-feedback equation,
while the estimator's, which those weights do not touch, is reused.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from . import solutions, structured_riccati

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
    """Gain k (p x n), DARE solution x (n x n), its relative residual, the solver used."""

    k: np.ndarray
    x: np.ndarray
    residual: float
    solver: str


def dare_residual(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> float:
    """Relative residual of the DARE at x."""
    bx = b.T @ x
    gain = np.linalg.solve(r + bx @ b, bx @ a)
    res = a.T @ x @ a - (bx @ a).T @ gain + q - x
    return float(np.linalg.norm(res) / max(1.0, np.linalg.norm(x)))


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
            return LqrSolution(k=_gain(a, b, r, x), x=x, residual=residual, solver=str(known["solver"]))
    solution = _solve(a, b, q, r, baseline)
    solutions.save(name, {"x": solution.x, "solver": np.array(solution.solver)})
    return solution


def _gain(a: np.ndarray, b: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    bx = b.T @ x
    return np.linalg.solve(r + bx @ b, bx @ a)


def _solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, baseline: bool) -> LqrSolution:
    x, certified, solver, residual = None, False, "sda", np.inf
    if not baseline and structured_riccati.worth_trying(a):
        x, certified = structured_riccati.structured_sda(a, b, q, r)
        solver = "sda-structured"
        residual = _checked(a, b, q, r, x)
    if not (baseline or residual <= RESIDUAL_TOL):
        x, certified = _sda(a, b, q, r)
        solver = "sda"
        residual = _checked(a, b, q, r, x)
    if not residual <= RESIDUAL_TOL:
        certified = False
        solver = "scipy"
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
    return LqrSolution(k=k, x=x, residual=residual, solver=solver)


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
