"""The nonzeros of the augmented systems' matrices: at N = 2000 their A and Q are 2007 x 2007 (32 MB) with about
2000 nonzeros, and each is read several times per equation (the solution's key, the delay-line structure, the
residual's sparse A).

`np.flatnonzero(m)` on such a matrix takes about 21 ms, `np.flatnonzero(m != 0)` about 5 ms (a comparison
then a scan of booleans); the two give the same positions (-0.0 is zero, nan is not, in both).
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

__all__ = ["SPARSE_BELOW", "nonzeros", "operator"]

SPARSE_BELOW = 0.1
"""A matrix with at most this fraction of nonzeros is applied as a CSR matrix (`operator`)."""


def nonzeros(m: np.ndarray) -> np.ndarray:
    """The flat positions of m's nonzeros, ascending (as `np.flatnonzero(m)`)."""
    return np.flatnonzero(np.asarray(m) != 0)


def operator(m: np.ndarray) -> np.ndarray | sparse.csr_matrix:
    """m as a CSR matrix when at most SPARSE_BELOW of it is nonzero (its entries in row-major order, as
    `sparse.csr_matrix(m)` stores them, so that products sum in the same order), else m itself."""
    where = nonzeros(m)
    if where.size > SPARSE_BELOW * m.size:
        return m
    rows, cols = np.divmod(where, m.shape[1])
    return sparse.csr_matrix((m.reshape(-1)[where], (rows, cols)), shape=m.shape)
