"""The dense structure-preserving doubling algorithm (SDA; Chu, Fan, Lin, 2005).

From A_0 = A, G_0 = B R^-1 B^T, H_0 = Q, each doubling computes, with W = I + G_k H_k,
    A_(k+1) = A_k W^-1 A_k,   G_(k+1) = G_k + A_k W^-1 G_k A_k^T,   H_(k+1) = H_k + A_k^T H_k W^-1 A_k,
and H_k converges quadratically to the stabilising X while A_k ~ (A - B K)^(2^k) goes to zero, which
certifies the closed loop Schur. ~17 n^3 flops a doubling; `structured` does the early ones cheaper.
"""

from __future__ import annotations

import numpy as np

from .dare import Attempt
from .limits import CERTIFY, MAX_DOUBLINGS

__all__ = ["dense_sda", "doublings", "finished", "solve"]


def solve(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> Attempt:
    """The dense SDA as a `dlqr` method (it finds no poles)."""
    return Attempt(*dense_sda(a, b, q, r))


def dense_sda(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, bool]:
    """(X, certified) of the DARE by dense doublings from A_0 = A, G_0 = B R^-1 B^T, H_0 = Q; (None, False)
    when an iterate breaks down."""
    with np.errstate(over="ignore", invalid="ignore"):
        return doublings(
            a.copy(), b @ np.linalg.solve(r, b.T), q.copy(), max(1.0, float(np.linalg.norm(a))), MAX_DOUBLINGS
        )


def doublings(
    ak: np.ndarray, gk: np.ndarray, hk: np.ndarray, scale: float, iters: int
) -> tuple[np.ndarray | None, bool]:
    """At most `iters` dense doublings from (A_k, G_k, H_k); certified against scale = max(1, ||A||)."""
    n = ak.shape[0]
    eye = np.eye(n)
    gk = 0.5 * (gk + gk.T)
    for _ in range(iters):
        try:
            sol = np.linalg.solve(eye + gk @ hk, np.hstack([ak, gk]))
        except np.linalg.LinAlgError:
            return None, False
        w_a, w_g = sol[:, :n], sol[:, n:]
        h_next = hk + ak.T @ hk @ w_a
        gk = gk + ak @ w_g @ ak.T
        gk = 0.5 * (gk + gk.T)
        ak = ak @ w_a
        h_next = 0.5 * (h_next + h_next.T)
        done, certified = finished(h_next, hk, ak, scale)
        hk = h_next
        if done:
            return (None, False) if certified is None else (hk, certified)
    return hk, False


def finished(h_next: np.ndarray, h: np.ndarray, ak: np.ndarray, scale: float) -> tuple[bool, bool | None]:
    """(stop, certified) after a doubling: stop on a non-finite iterate (certified None), on no change in
    H, or when ||A_k|| <= CERTIFY scale, which certifies a Schur closed loop (A_k ~ (A - B K)^(2^k))."""
    if not (np.all(np.isfinite(h_next)) and np.all(np.isfinite(ak))):
        return True, None
    small = bool(np.linalg.norm(ak) <= CERTIFY * scale)
    change = np.linalg.norm(h_next - h) / max(1.0, float(np.linalg.norm(h_next)))
    return bool(change < 1e-15 or small), small
