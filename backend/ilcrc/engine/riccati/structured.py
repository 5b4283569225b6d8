"""SDA whose first doublings keep the augmented systems' structure (sparse + low rank).

The augmented A of every design is sparse (a cyclic shift plus small coupling blocks), G0 = B R^-1 B^T has
rank p and H0 = Q. For as long as 2^k is small against the state count, the SDA iterates keep that form:

  A_k = P_k + L_k R_k^T   with P_k = A^(2^k) sparse (the shift's powers are shifts; the coupling blocks
                          fill to n_plant x N at most) and L_k, R_k of rank l_k <= 2 l_(k-1) + g_(k-1),
  G_k = E_k E_k^T         with E_k of rank g_k = 2^k p (push-through: W^-1 G = E (I + E^T H E)^-1 E^T),
  H_k                     dense, updated with O(n^2 (l_k + g_k + nnz(P_k)/n)) work.

(L_k R_k^T is recompressed each step; measured on the gantry systems, l_k = g_k - 1.)

So these doublings cost O(n^2 rank) instead of the dense O(n^3). Once the ranks reach a fraction of n (or
A^(2^k) grows, for an unstable open loop, so that P_k + L_k R_k^T would cancel digits) A_k is assembled;
G_k stays factored (6 n^3 + O(n^2 g) flops a doubling instead of ~17 n^3) until g_k > 0.6 n; then the
plain dense SDA (`doubling`) finishes. The iteration is algebraically the dense SDA; `dlqr` checks the
residual as for any method.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg, sparse

from .dare import Attempt
from .doubling import doublings, finished
from .limits import CERTIFY, MAX_DOUBLINGS

__all__ = ["solve", "structured_sda", "worth_trying"]

_RANK_FRACTION = 0.35
"""Leave the structured form once l_k + g_k would exceed this fraction of n."""
_LOW_RANK_G = 0.6
"""Then keep G_k = E_k E_k^T factored while its rank is below this fraction of n."""
_MIN_STATES = 120
_MAX_GROWTH = 1e3
"""Leave it once A^(2^k) has grown this much (unstable open loop): A_k = P_k + L_k R_k^T would cancel."""


def worth_trying(a: np.ndarray) -> bool:
    """Large and sparse enough that the structured doublings pay."""
    n = a.shape[0]
    return n >= _MIN_STATES and np.count_nonzero(a) <= 0.1 * n * n


def solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> Attempt:
    """The structured SDA as a `dlqr` method: no answer for a system too small or too dense for it to pay."""
    if not worth_trying(a):
        return Attempt(None, False)
    return Attempt(*structured_sda(a, b, q, r))


def structured_sda(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, bool]:
    """(X, certified) as `doubling.dense_sda`, or (None, False) when the iteration breaks down."""
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            return _iterate(a, b, q, r)
        except (np.linalg.LinAlgError, ValueError):
            return None, False


def _iterate(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, bool]:
    n = a.shape[0]
    scale = max(1.0, float(np.linalg.norm(a)))
    p_k = sparse.csr_matrix(a)
    left = np.zeros((n, 0))
    right = np.zeros((n, 0))
    # G0 = B R^-1 B^T = E E^T with E = B chol(R)^-T.
    e = linalg.solve_triangular(linalg.cholesky(r, lower=True), b.T, lower=True).T
    h = np.array(q, dtype=float, copy=True)
    h = 0.5 * (h + h.T)
    for it in range(MAX_DOUBLINGS):
        g_rank, l_rank = e.shape[1], left.shape[1]
        grown = p_k.nnz and float(np.max(np.abs(p_k.data))) > _MAX_GROWTH * scale
        if 2 * l_rank + 2 * g_rank > _RANK_FRACTION * n or grown:
            return _low_rank_g(p_k.toarray() + left @ right.T, e, h, scale, MAX_DOUBLINGS - it)
        he = h @ e
        m = np.eye(g_rank) + e.T @ he
        m = 0.5 * (m + m.T)
        cm = linalg.cholesky(m, lower=True)
        # A_k E and Z = E^T H A_k (g x n)
        ae = p_k @ e + left @ (right.T @ e)
        z = (p_k.T @ he + right @ (left.T @ he)).T
        # H_{k+1} = H + A^T H A - Z^T M^-1 Z
        hp = (p_k.T @ h).T  # H P  (n x n), sparse work
        php = p_k.T @ hp  # P^T H P
        hl = h @ left
        t1 = p_k.T @ hl  # P^T H L
        lhl = left.T @ hl
        cross = t1 @ right.T
        w = linalg.solve_triangular(cm, z, lower=True)
        h_next = h + php + cross + cross.T + right @ (lhl @ right.T) - w.T @ w
        h_next = 0.5 * (h_next + h_next.T)
        # A_{k+1} = A_k^2 - (A E) M^-1 Z, with A_k^2 = P^2 + [P L + L (R^T L), L] [R, P^T R]^T
        minv_z = linalg.cho_solve((cm, True), z)
        rtl = right.T @ left
        new_left = np.hstack([p_k @ left + left @ rtl, left, -ae])
        new_right = np.hstack([right, p_k.T @ right, minv_z.T])
        new_left, new_right = _compress(new_left, new_right)
        p_k = (p_k @ p_k).tocsr()
        # G_{k+1} = E E^T + (A E) M^-1 (A E)^T
        e = np.hstack([e, linalg.solve_triangular(cm, ae.T, lower=True).T])
        if not (np.all(np.isfinite(h_next)) and np.all(np.isfinite(new_left)) and np.all(np.isfinite(new_right))):
            return None, False
        change = np.linalg.norm(h_next - h) / max(1.0, float(np.linalg.norm(h_next)))
        h, left, right = h_next, new_left, new_right
        if change < 1e-15:
            ak = p_k.toarray() + left @ right.T
            return h, bool(np.linalg.norm(ak) <= CERTIFY * scale)
    return h, False


def _compress(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """L R^T with its numerically null directions dropped (relative 1e-15 of its 2-norm)."""
    if left.shape[1] == 0:
        return left, right
    ql, rl = np.linalg.qr(left)
    qr_, rr = np.linalg.qr(right)
    u, s, vt = np.linalg.svd(rl @ rr.T)
    keep = int(np.sum(s > 1e-15 * s[0])) if s[0] > 0 else 0
    return ql @ (u[:, :keep] * s[:keep]), qr_ @ vt[:keep].T


def _low_rank_g(
    ak: np.ndarray, e: np.ndarray, h: np.ndarray, scale: float, iters: int
) -> tuple[np.ndarray | None, bool]:
    """SDA doublings with A_k dense but G_k = E E^T still of rank g < n: 6 n^3 + O(n^2 g) flops each
    (A^T H A, A A) instead of the dense ~17 n^3; then the dense SDA."""
    n = ak.shape[0]
    for it in range(iters):
        if e.shape[1] > _LOW_RANK_G * n:
            return doublings(ak, e @ e.T, h, scale, iters - it)
        he = h @ e
        m = np.eye(e.shape[1]) + e.T @ he
        cm = linalg.cholesky(0.5 * (m + m.T), lower=True)
        ae = ak @ e
        z = he.T @ ak
        w = linalg.solve_triangular(cm, z, lower=True)
        h_next = h + ak.T @ (h @ ak) - w.T @ w
        h_next = 0.5 * (h_next + h_next.T)
        ak = ak @ ak - ae @ linalg.cho_solve((cm, True), z)
        e = np.hstack([e, linalg.solve_triangular(cm, ae.T, lower=True).T])
        done, certified = finished(h_next, h, ak, scale)
        h = h_next
        if done:
            return (None, False) if certified is None else (h, certified)
    return h, False
