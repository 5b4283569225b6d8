"""Frequency responses of state-space blocks on many points z, via one complex Schur form."""

from __future__ import annotations

import numpy as np
from scipy import linalg

__all__ = ["freqresp"]


def freqresp(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """C (zI - A)^-1 B + D at each z of zs, shape (len(zs), rows of C, columns of B).

    A = Q T Q^H once (O(n^3)); then each point is a triangular solve (O(n^2)) with zI - T, whose off-diagonal
    part is the same for every z: only its diagonal is rewritten.
    """
    t, q = linalg.schur(a, output="complex")
    bt = q.conj().T @ b
    ct = c @ q
    diagonal = np.diag(t).copy()
    shifted = -t
    out = np.empty((len(zs), c.shape[0], b.shape[1]), dtype=complex)
    for i, z in enumerate(zs):
        np.fill_diagonal(shifted, z - diagonal)
        out[i] = ct @ linalg.solve_triangular(shifted, bt, check_finite=False) + d
    return out
