"""The discrete algebraic Riccati equation itself: a solution's defect, relative residual and LQR gain, and
what every method returns (`Attempt`).

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,   K = (R + B^T X B)^-1 B^T X A.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .sparsity import operator

__all__ = ["Attempt", "defect", "gain", "residual"]


class Attempt(NamedTuple):
    """One method's answer: X (None when it failed or does not apply), whether it certified A - BK Schur,
    and the closed-loop poles where it found them."""

    x: np.ndarray | None
    certified: bool
    poles: np.ndarray | None = None


def gain(a: np.ndarray, b: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """K (p x n) of the solution x."""
    bx = b.T @ x
    return np.linalg.solve(r + bx @ b, bx @ a)


def defect(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q - X, with A^T X A formed with A sparse when it is (the
    augmented systems): O(n nnz(A)) instead of 4 n^3; the sum in place, left to right (no n x n temporaries)."""
    op = operator(a)
    x_a = (op.T @ x.T).T
    out = np.asarray(op.T @ x_a)  # a fresh array, dense or sparse op: the sums below go into it
    out -= (b.T @ x_a).T @ gain(a, b, r, x)
    out += q
    out -= x
    return out


def residual(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> float:
    """||defect||_F / max(1, ||X||_F)."""
    return float(np.linalg.norm(defect(a, b, q, r, x)) / max(1.0, float(np.linalg.norm(x))))
