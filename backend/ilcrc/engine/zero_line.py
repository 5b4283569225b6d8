"""The zero-line loop of `delay_lines` stepped through one trial, compiled (numba): from R = 0 the lines'
reads are a causal convolution of what was written, eta(i) = sum_(t < i) Lambda(i-1-t) g(t), with
Lambda(j) = Hc S^j Gc; per sample that sum and two small matrix products, where a Python loop costs tens of
microseconds a sample."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["zero_line_loop"]


@njit(cache=True)
def zero_line_loop(
    lam: np.ndarray, to_y: np.ndarray, to_s: np.ndarray, unit: np.ndarray, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """v(i) = [eta(i); s(i); x(i)] (plus `unit` at i = 0), eta(i) = sum_(t < i) lam(i-1-t) g(t),
    y(i) = to_y v(i) (its last g rows are g(i)), s(i+1) = to_s v(i); O(N^2 h g) multiply-adds, each
    eta(i) as h vector-matrix products over the lags so far."""
    n, h, g = lam.shape
    ny, cols = to_y.shape[0], unit.shape[1]
    y = np.empty((n, ny, cols))
    s_rec = np.empty((n, s.shape[0], cols))
    lags = np.empty((h, n * g))  # lags[b, k g + a] = lam[n - 1 - k, b, a]: eta(i) reads the last i blocks
    for k in range(n):
        for b in range(h):
            lags[b, k * g : (k + 1) * g] = lam[n - 1 - k, b]
    written = np.zeros((n, g, cols))
    v = np.zeros_like(unit)
    for i in range(n):
        v[:] = 0.0
        if i:
            past = written[:i].reshape(i * g, cols)
            for b in range(h):
                v[b] = lags[b, (n - i) * g :] @ past
        v[h : h + s.shape[0]] = s
        if i == 0:
            v += unit
        y[i] = to_y @ v
        written[i] = y[i, ny - g :]
        s = to_s @ v
        s_rec[i] = s
    return y, s_rec
