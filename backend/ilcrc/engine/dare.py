"""The discrete algebraic Riccati equation itself: a solution's relative residual and its LQR gain.

X = A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q,   K = (R + B^T X B)^-1 B^T X A.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["defect", "gain", "residual"]


def gain(a: np.ndarray, b: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """K (p x n) of the solution x."""
    bx = b.T @ x
    return np.linalg.solve(r + bx @ b, bx @ a)


def defect(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A^T X A - A^T X B (R + B^T X B)^-1 B^T X A + Q - X, with A^T X A formed with A sparse when it is (the
    augmented systems): O(n nnz(A)) instead of 4 n^3."""
    op = sparse.csr_matrix(a) if np.count_nonzero(a) <= 0.1 * a.size else a
    x_a = (op.T @ x.T).T
    return op.T @ x_a - (b.T @ x_a).T @ gain(a, b, r, x) + q - x


def residual(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, x: np.ndarray) -> float:
    """||defect||_F / max(1, ||X||_F)."""
    return float(np.linalg.norm(defect(a, b, q, r, x)) / max(1.0, np.linalg.norm(x)))
