"""A real basis of the pencil's stable deflating subspace, assembled from M(lam)'s null vectors (compiled).

For each stable eigenvalue lam (`spectral`) with null vector [u_sigma; w_sigma] of M(lam) (`pencil`), let
y = lam G w_sigma - E u_sigma ((S - lam) u = y on sigma) and v = E^T w_sigma. With zeta = 1 - lam^N and
p = lam^(N-1-h), h the hops from the coupled tap to the line tap, the eigenvector on the line is

    u += p y_j / zeta,
    w += q (h lam^N + N - h) p y_j / zeta^2 + lam^2 p v_j / zeta      (h > 0),
    w += q N p y_j / zeta^2 + lam v_j / zeta                          (h = 0),

summed over the coupled taps j (the closed forms of P1, P2 and P3 in `pencil`, where every power of lam is
lam^N or lam^(+-1) times p); off the line u = -y / lam and w = -(Q y) / lam + lam v. Each pair u, w is
scaled to |u| = 1 and written straight into the real basis that X = W U^-1 is solved in: a real pole's
vector turned real by the phase of its largest entry, a complex pair's real and imaginary parts (the lower
half-plane poles are those parts' conjugates). O(N) per tap and pole, no n x n complex array (512 MB at
N = 2000).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["real_basis"]

_BLOCK = 64
"""lam^e = lam^(_BLOCK i) lam^j from two short tables of exp: accurate to a few ulps at every e."""


@njit(cache=True, error_model="numpy")
def real_basis(
    lam: np.ndarray,
    log_lam: np.ndarray,
    zetas: np.ndarray,
    null: np.ndarray,
    rows: np.ndarray,
    taps: int,
    start: int,
    step: int,
    q_line: float,
    sigma: np.ndarray,
    on_line: np.ndarray,
    e: np.ndarray,
    g: np.ndarray,
    q_rest: np.ndarray,
    n: int,
) -> tuple[np.ndarray, np.ndarray]:
    """(Ut, Wt), (n, n) real with one basis vector a row, from the poles lam, their logarithms and zeta (those
    that M(lam) and its null vectors were made with: near |lam| = 1, 1 / zeta^2 turns a last-digit difference
    in log(lam) into 1e-11 of w). Pole k goes to row rows[k, 0] (its real part,
    after the phase for a real pole) and, for a complex pole, rows[k, 1] (its imaginary part); rows[k, 0] < 0
    leaves pole k out (the conjugate of one kept)."""
    s = sigma.shape[0]
    ut = np.zeros((n, n))
    wt = np.zeros((n, n))
    cu = np.empty(n, np.complex128)
    cw = np.empty(n, np.complex128)
    y = np.empty(s, np.complex128)
    v = np.empty(s, np.complex128)
    blocks = (taps + _BLOCK - 1) // _BLOCK
    low = np.empty(_BLOCK, np.complex128)
    high = np.empty(blocks, np.complex128)
    for k in range(lam.shape[0]):
        if rows[k, 0] < 0:
            continue
        z, log_z, zeta = lam[k], log_lam[k], zetas[k]
        z_n = 1.0 - zeta
        for i in range(_BLOCK):
            low[i] = np.exp(i * log_z)
        for i in range(blocks):
            high[i] = np.exp(_BLOCK * i * log_z)
        for i in range(s):
            acc_y, acc_v = 0j, 0j
            for c in range(s):
                acc_y += z * g[i, c] * null[k, s + c] - e[i, c] * null[k, c]
                acc_v += e[c, i] * null[k, s + c]
            y[i], v[i] = acc_y, acc_v
        for i in range(n):
            cu[i], cw[i] = 0j, 0j
        for j in range(s):
            if not on_line[j]:
                acc = 0j
                for c in range(s):
                    acc += q_rest[j, c] * y[c]
                cu[sigma[j]] = -y[j] / z
                cw[sigma[j]] = -acc / z + z * v[j]
                continue
            tap = sigma[j] - start
            uy = y[j] / zeta
            wy = q_line * uy / zeta
            wv = v[j] / zeta
            for i in range(taps):
                h = (step * (i - tap)) % taps
                exponent = taps - 1 - h
                p = high[exponent // _BLOCK] * low[exponent % _BLOCK]
                cu[start + i] += p * uy
                if h == 0:
                    cw[start + i] += taps * p * wy + z * wv
                else:
                    cw[start + i] += (h * z_n + (taps - h)) * p * wy + z * z * p * wv
        norm, largest, where = 0.0, -1.0, 0
        for i in range(n):
            size = cu[i].real ** 2 + cu[i].imag ** 2
            norm += size
            if size > largest:
                largest, where = size, i
        factor = 1.0 / np.sqrt(norm) + 0j
        if rows[k, 1] < 0:  # a real pole: turned real by the phase of its largest entry
            factor = factor * abs(cu[where]) / cu[where]
        row = rows[k, 0]
        for i in range(n):
            ut[row, i] = (cu[i] * factor).real
            wt[row, i] = (cw[i] * factor).real
        if rows[k, 1] >= 0:
            row = rows[k, 1]
            for i in range(n):
                ut[row, i] = (cu[i] * factor).imag
                wt[row, i] = (cw[i] * factor).imag
    return ut, wt
