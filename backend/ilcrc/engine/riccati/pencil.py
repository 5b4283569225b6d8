"""M(lam), the delay-line pencil reduced to the coupled states, and tr(M^-1 dM/dlam), compiled (numba).

With P1 = (S - lam)^-1, P2 = (I - lam S^T)^-1 Q (S - lam)^-1 and P3 = (I - lam S^T)^-1 on sigma
(`spectral`'s module docstring),
    M(lam) = I - [[-P1 E, lam P1 G], [-P2 E, lam (P2 G + P3 E^T)]].
P1, P2, P3 are block diagonal on sigma: off the line -I / lam, -Q / lam and I; on the line's t coupled taps
(t x t, h = h(a, b), h' = h(b, a), zeta = 1 - lam^N)
    P1 = lam^(N-1-h) / zeta,   P3 = lam^h' / zeta,   P2 = q ((N - h') lam^(N-1+h') + h' lam^(h'-1)) / zeta^2.
So each product with E, G or E^T costs O(t^2 s + o s) (o = |sigma| - t, the off-line products with Q made
once). Newton's step on chi needs chi'/chi = tr(M^-1 dM) + the factors' log-derivatives: one LU of M
(2|sigma| square, partial pivoting) and its solves, per lam, with no numpy call in between (a batched
numpy evaluation spent as much time building M from a dozen temporaries as solving it). A float division
by zero gives inf or nan (error_model "numpy"); a complex one raises, so no lam or zeta passed may be zero
(`spectral` leaves them out).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["Coupling", "null_vectors", "reduced_matrix", "trace_of_solve"]

_SINGULAR_STEPS = 2
"""Inverse-iteration steps on M^H M: each divides the error by (sigma_2 / sigma_min)^2."""

Coupling = tuple[np.ndarray, ...]
"""(on, off, hops, e, g, e_t, q_e, q_g): positions in sigma on and off the line, h(a, b) between the coupled
taps, E, G and E^T on sigma, and Q E, Q G on the off-line rows (Q restricted to them; zero rows on the line)."""


@njit(cache=True, error_model="numpy")
def _line_blocks(lam: complex, zeta: complex, taps: int, q_line: float, hops: np.ndarray, slopes: bool) -> np.ndarray:
    """(6, t, t): P1, P2, P3 on the coupled taps, then their derivatives in lam (zero unless `slopes`)."""
    t = hops.shape[0]
    out = np.zeros((6, t, t), np.complex128)
    log_lam = np.log(lam)
    grow = taps * np.exp((taps - 1) * log_lam) / zeta  # d(1/zeta)/dlam = grow / zeta
    for i in range(t):
        for j in range(t):
            h_ab, h_ba = hops[i, j], hops[j, i]
            k1 = taps - 1 - h_ab
            p1 = np.exp(k1 * log_lam) / zeta
            p3 = np.exp(h_ba * log_lam) / zeta
            kernel = (taps - h_ba) * np.exp((taps - 1 + h_ba) * log_lam) + h_ba * np.exp((h_ba - 1) * log_lam)
            out[0, i, j], out[1, i, j], out[2, i, j] = p1, q_line * kernel / zeta / zeta, p3
            if slopes:
                dkernel = (taps - h_ba) * (taps - 1 + h_ba) * np.exp((taps - 2 + h_ba) * log_lam) + h_ba * (
                    h_ba - 1
                ) * np.exp((h_ba - 2) * log_lam)
                out[3, i, j] = k1 * np.exp((k1 - 1) * log_lam) / zeta + grow * p1
                out[4, i, j] = q_line * (dkernel + 2 * grow * kernel) / zeta / zeta
                out[5, i, j] = h_ba * np.exp((h_ba - 1) * log_lam) / zeta + grow * p3
    return out


@njit(cache=True, error_model="numpy")
def _add_product(
    out: np.ndarray,
    row: int,
    column: int,
    scale: complex,
    line: np.ndarray,
    rest: complex,
    on: np.ndarray,
    off: np.ndarray,
    y: np.ndarray,
    y_off: np.ndarray,
) -> None:
    """out[row:, column:] += scale P y (s x s), for P = `line` on the coupled taps and `rest` times the
    identity off the line; y_off holds the off-line rows of the product (y's, or Q's times y's)."""
    for i in range(len(on)):
        for j in range(len(on)):
            f = scale * line[i, j]
            for c in range(y.shape[1]):
                out[row + on[i], column + c] += f * y[on[j], c]
    f = scale * rest
    for i in off:
        for c in range(y.shape[1]):
            out[row + i, column + c] += f * y_off[i, c]


@njit(cache=True, error_model="numpy")
def _assemble(
    lam: complex, zeta: complex, taps: int, q_line: float, coupling: Coupling, slopes: bool
) -> tuple[np.ndarray, np.ndarray]:
    """(M, dM/dlam) at lam, dM zero unless `slopes`: M = I + [[P1 E, -lam P1 G], [P2 E, -lam (P2 G + P3 E^T)]]
    and, by the product rule on the second block column, dM = [[P1' E, -lam P1' G - P1 G], [P2' E,
    -lam (P2' G + P3' E^T) - (P2 G + P3 E^T)]]."""
    on, off, hops, e, g, e_t, q_e, q_g = coupling
    s = e.shape[0]
    p = _line_blocks(lam, zeta, taps, q_line, hops, slopes)
    inverse, one, zero = -1 / lam, complex(1.0), complex(0.0)  # off the line: P1 = P2 / Q = -I / lam, P3 = I
    m = np.zeros((2 * s, 2 * s), np.complex128)
    dm = np.zeros((2 * s, 2 * s), np.complex128)
    for i in range(2 * s):
        m[i, i] = 1.0
    _add_product(m, 0, 0, one, p[0], inverse, on, off, e, e)
    _add_product(m, s, 0, one, p[1], inverse, on, off, e, q_e)
    _add_product(m, 0, s, -lam, p[0], inverse, on, off, g, g)
    _add_product(m, s, s, -lam, p[1], inverse, on, off, g, q_g)
    _add_product(m, s, s, -lam, p[2], one, on, off, e_t, e_t)
    if slopes:
        slope = inverse * inverse  # d(-1/lam)/dlam off the line; P3's is zero
        _add_product(dm, 0, 0, one, p[3], slope, on, off, e, e)
        _add_product(dm, s, 0, one, p[4], slope, on, off, e, q_e)
        _add_product(dm, 0, s, -lam, p[3], slope, on, off, g, g)
        _add_product(dm, 0, s, -one, p[0], inverse, on, off, g, g)
        _add_product(dm, s, s, -lam, p[4], slope, on, off, g, q_g)
        _add_product(dm, s, s, -lam, p[5], zero, on, off, e_t, e_t)
        _add_product(dm, s, s, -one, p[1], inverse, on, off, g, q_g)
        _add_product(dm, s, s, -one, p[2], one, on, off, e_t, e_t)
    return m, dm


@njit(cache=True, error_model="numpy")
def reduced_matrix(lam: np.ndarray, zeta: np.ndarray, taps: int, q_line: float, coupling: Coupling) -> np.ndarray:
    """M(lam) for each lam (with zeta = 1 - lam^N): (len(lam), 2s, 2s)."""
    s = coupling[3].shape[0]
    out = np.empty((len(lam), 2 * s, 2 * s), np.complex128)
    for k in range(len(lam)):
        out[k] = _assemble(lam[k], zeta[k], taps, q_line, coupling, False)[0]
    return out


@njit(cache=True, error_model="numpy")
def trace_of_solve(lam: np.ndarray, zeta: np.ndarray, taps: int, q_line: float, coupling: Coupling) -> np.ndarray:
    """tr(M(lam)^-1 dM/dlam) for each lam; inf where M is singular to the last digit (lam a root)."""
    out = np.empty(len(lam), np.complex128)
    for k in range(len(lam)):
        m, dm = _assemble(lam[k], zeta[k], taps, q_line, coupling, True)
        out[k] = _lu_trace(m, dm)
    return out


@njit(cache=True, error_model="numpy")
def _lu_trace(m: np.ndarray, dm: np.ndarray) -> complex:
    """tr(m^-1 dm) by LU with partial pivoting (m and dm overwritten); inf for an exactly singular m."""
    n = m.shape[0]
    for j in range(n):
        pivot = j
        for i in range(j + 1, n):
            if abs(m[i, j]) > abs(m[pivot, j]):
                pivot = i
        if m[pivot, j] == 0:
            return complex(np.inf)
        if pivot != j:
            for c in range(n):
                m[j, c], m[pivot, c] = m[pivot, c], m[j, c]
                dm[j, c], dm[pivot, c] = dm[pivot, c], dm[j, c]
        for i in range(j + 1, n):
            f = m[i, j] / m[j, j]
            m[i, j] = f
            for c in range(j + 1, n):
                m[i, c] -= f * m[j, c]
            for c in range(n):
                dm[i, c] -= f * dm[j, c]
    total = 0j
    x = np.empty(n, np.complex128)
    for c in range(n):  # back substitution for column c, down to its own row
        for i in range(n - 1, c - 1, -1):
            acc = dm[i, c]
            for k in range(i + 1, n):
                acc -= m[i, k] * x[k]
            x[i] = acc / m[i, i]
        total += x[c]
    return total


@njit(cache=True, error_model="numpy")
def null_vectors(m: np.ndarray) -> np.ndarray:
    """A null vector [u; w] of each M(lam) (m: (count, 2s, 2s), lam a root): the right singular vector of its
    smallest singular value, by inverse iteration on M^H M from the solution of M z = 1, with the w half
    scaled to the u half's size (w = X u is far larger than u where X is, slow modes, and an unbalanced
    vector loses u's digits). (count, 2s)."""
    count, n = m.shape[0], m.shape[1]
    s = n // 2
    out = np.empty((count, n), np.complex128)
    for k in range(count):
        lu, perm = _lu(m[k].copy())
        z = _lu_solve(lu, perm, np.ones(n, np.complex128))
        ratio = np.sqrt(_squares(z, s, n) / _squares(z, 0, s))
        if not 0.0 < ratio < np.inf:  # a half that is zero (or nan): no scaling
            ratio = 1.0
        size = np.ones(n)
        for i in range(s, n):
            size[i] = ratio
        balanced = np.empty((n, n), np.complex128)
        v = np.empty(n, np.complex128)
        for i in range(n):
            v[i] = z[i] / size[i]
            for j in range(n):
                balanced[i, j] = m[k, i, j] * size[j] / size[i]
        lu, perm = _lu(balanced)
        for _ in range(_SINGULAR_STEPS):
            _normalise(v)
            y = _lu_solve_adjoint(lu, perm, v)
            _normalise(y)
            v = _lu_solve(lu, perm, y)
        _normalise(v)
        for i in range(n):
            out[k, i] = v[i] * size[i]
    return out


@njit(cache=True, error_model="numpy")
def _normalise(v: np.ndarray) -> None:
    """v / ||v|| in place (v left as it is when its norm is zero or not finite)."""
    norm = np.sqrt(_squares(v, 0, len(v)))
    if 0.0 < norm < np.inf:
        for i in range(len(v)):
            v[i] = v[i] / norm


@njit(cache=True, error_model="numpy")
def _squares(v: np.ndarray, start: int, stop: int) -> float:
    """sum |v_i|^2 over start <= i < stop."""
    total = 0.0
    for i in range(start, stop):
        total += v[i].real ** 2 + v[i].imag ** 2
    return total


@njit(cache=True, error_model="numpy")
def _lu(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """LU with partial pivoting in place (P m = L U, L unit lower), a zero pivot taken as 1e-16 of m's size
    (its rounding error): inverse iteration wants the large solution an exactly singular m has in its null
    direction, and a finite one."""
    n = m.shape[0]
    perm = np.arange(n)
    largest = 1.0
    for i in range(n):
        for j in range(n):
            largest = max(largest, abs(m[i, j]))
    tiny = 1e-16 * largest
    for j in range(n):
        pivot = j
        for i in range(j + 1, n):
            if abs(m[i, j]) > abs(m[pivot, j]):
                pivot = i
        if pivot != j:
            for c in range(n):
                m[j, c], m[pivot, c] = m[pivot, c], m[j, c]
            perm[j], perm[pivot] = perm[pivot], perm[j]
        if m[j, j] == 0:
            m[j, j] = tiny
        for i in range(j + 1, n):
            f = m[i, j] / m[j, j]
            m[i, j] = f
            for c in range(j + 1, n):
                m[i, c] -= f * m[j, c]
    return m, perm


@njit(cache=True, error_model="numpy")
def _lu_solve(lu: np.ndarray, perm: np.ndarray, b: np.ndarray) -> np.ndarray:
    """m^-1 b from `_lu`'s factors."""
    n = lu.shape[0]
    x = np.empty(n, np.complex128)
    for i in range(n):
        x[i] = b[perm[i]]
    for i in range(n):
        for c in range(i):
            x[i] -= lu[i, c] * x[c]
    for i in range(n - 1, -1, -1):
        for c in range(i + 1, n):
            x[i] -= lu[i, c] * x[c]
        x[i] /= lu[i, i]
    return x


@njit(cache=True, error_model="numpy")
def _lu_solve_adjoint(lu: np.ndarray, perm: np.ndarray, b: np.ndarray) -> np.ndarray:
    """m^-H b from `_lu`'s factors (m^H = U^H L^H P)."""
    n = lu.shape[0]
    y = b.copy()
    for i in range(n):
        for c in range(i):
            y[i] -= np.conj(lu[c, i]) * y[c]
        y[i] /= np.conj(lu[i, i])
    for i in range(n - 1, -1, -1):
        for c in range(i + 1, n):
            y[i] -= np.conj(lu[c, i]) * y[c]
    x = np.empty(n, np.complex128)
    for i in range(n):
        x[perm[i]] = y[i]
    return x
