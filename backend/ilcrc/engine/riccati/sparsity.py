"""The nonzeros of the augmented systems' matrices: at N = 2000 their A and Q are 2007 x 2007 (32 MB) with about
2000 nonzeros, and each is read several times per equation (the solution's key, the delay-line structure, the
residual's sparse A).

`np.flatnonzero(m)` on such a matrix takes about 21 ms, `np.flatnonzero(m != 0)` about 5 ms (a comparison
then a scan of booleans); the two give the same positions (-0.0 is zero, nan is not, in both).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["SPARSE_BELOW", "nonzeros", "operator", "sparse_positions"]

SPARSE_BELOW = 0.1
"""A matrix with at most this fraction of nonzeros is read by its nonzeros alone (`sparse_positions`)."""


def nonzeros(m: np.ndarray) -> np.ndarray:
    """The flat positions of m's nonzeros, ascending (as `np.flatnonzero(m)`)."""
    return np.flatnonzero(np.asarray(m) != 0)


def sparse_positions(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(flat positions, rows, columns) of the nonzeros of a 2-D m, in row-major order, when at most SPARSE_BELOW
    of it is nonzero; None when more is."""
    where = nonzeros(m)
    if where.size > SPARSE_BELOW * m.size:
        return None
    rows, cols = np.divmod(where, m.shape[1])
    return where, rows, cols


def operator(m: np.ndarray) -> np.ndarray | sparse.csr_matrix:
    """m as a CSR matrix when it is sparse (`sparse_positions`; its entries in row-major order, as
    `sparse.csr_matrix(m)` stores them, so that products sum in the same order), else m itself."""
    found = sparse_positions(m)
    if found is None:
        return m
    where, rows, cols = found
    return sparse.csr_matrix((m.reshape(-1)[where], (rows, cols)), shape=m.shape)
