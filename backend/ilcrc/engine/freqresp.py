"""Frequency responses on many points z: of state-space blocks (one complex Schur form), of a closed loop
around a delay line (partial fractions over the line's eigenvalues), of a plant, of the equivalent system H
from a loop, and of gains read or injected along a delay line's taps."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy import linalg

from .riccati.spectral import find_line

if TYPE_CHECKING:
    from .plants import Plant

__all__ = ["closed_loop_freqresp", "freqresp", "loop_h", "plant_response", "tap_sum"]

_MAX_COUPLING = 64
"""Most columns of the low-rank part in `closed_loop_freqresp` (beyond: the Schur form is cheaper)."""


def freqresp(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """C (zI - A)^-1 B + D at each z of zs, shape (len(zs), rows of C, columns of B).

    A = Q T Q^H once (O(n^3)); then each point is a triangular solve (O(n^2)) with zI - T, whose off-diagonal
    part is the same for every z: only its diagonal is rewritten. The complex T comes from the real Schur
    form (`rsf2csf` rotates its 2 x 2 blocks): LAPACK's complex Schur of a real A costs about five times as
    much (0.37 s against 0.07 + 0.03 s for the 207-state controller of the gantry at N = 200).
    """
    t, q = linalg.rsf2csf(*linalg.schur(a, output="real"))
    bt = q.conj().T @ b
    ct = c @ q
    diagonal = np.diag(t).copy()
    shifted = -t
    out = np.empty((len(zs), c.shape[0], b.shape[1]), dtype=complex)
    for i, z in enumerate(zs):
        np.fill_diagonal(shifted, z - diagonal)
        out[i] = ct @ linalg.solve_triangular(shifted, bt, check_finite=False) + d
    return out


def closed_loop_freqresp(
    a: np.ndarray, u: np.ndarray, vt: np.ndarray, b: np.ndarray, c: np.ndarray, zs: np.ndarray
) -> np.ndarray:
    """C (zI - F)^-1 B at each z of zs for F = A - U Vt, where A is an N-tap delay line S (a cyclic shift,
    `find_line`) plus a coupling on a few columns and U Vt has low rank: the estimator-based controllers of
    Sections 3.1 and 3.2, F = Aa - Ba K - Lo (Ca - Da K) of (27) and (36), whose dense F would need an
    O(n^3) Schur form (about 10 s at N = 2000).

    Write F = S_0 - W Zt, with S_0 the shift on the line (zero elsewhere), W = [-(A - S_0)[:, s], U] and
    Zt = [I[s, :]; Vt] over the columns s where A - S_0 is nonzero. With R = (zI - S_0)^-1, Woodbury gives
        C (zI - F)^-1 B = C R B - C R W (I + Zt R W)^-1 Zt R B,
    and every X R Y is a sum of partial fractions over the eigenvalues w_k of S (the N-th roots of unity;
    its eigenvectors are Fourier modes, so X and Y are transformed by one FFT each):
        X R Y = sum_k (X V)[:, k] (V^-1 Y)[k, :] / (z - w_k) + X_off Y_off / z,
    one (len(zs), N) x (N, rows x columns) product. Falls back to `freqresp` of F without such a line.
    """
    line = find_line(a)
    if line is not None:
        start, taps, _ = line
        rest = a.copy()
        rest[start : start + taps, start : start + taps] = 0.0
        coupled = np.flatnonzero(rest.any(axis=0))
        if len(coupled) + u.shape[1] <= _MAX_COUPLING:
            w = np.hstack([-rest[:, coupled], u])
            pick = np.zeros((len(coupled), a.shape[0]))  # I[coupled, :] without the n x n identity
            pick[np.arange(len(coupled)), coupled] = 1.0
            zt = np.vstack([pick, vt])
            g = _shift_resolvent(np.vstack([c, zt]), np.hstack([b, w]), line, zs)
            nc, nb = c.shape[0], b.shape[1]
            inner = np.eye(w.shape[1]) + g[:, nc:, nb:]
            return g[:, :nc, :nb] - g[:, :nc, nb:] @ np.linalg.solve(inner, g[:, nc:, :nb])
    return freqresp(a - u @ vt, b, c, np.zeros((c.shape[0], b.shape[1])), zs)


def _shift_resolvent(x: np.ndarray, y: np.ndarray, line: tuple[int, int, int], zs: np.ndarray) -> np.ndarray:
    """X (zI - S_0)^-1 Y at each z: S_0 is the cyclic shift on the line (start, N, step), zero off it.

    S e_b = e_(b + step) is S = V diag(w) V^-1 with V[j, k] = exp(2 pi i j k / N) and w_k = exp(-2 pi i step k / N),
    so X V = N ifft(X) and V^-1 Y = fft(Y) / N along the line; off it (zI)^-1 = I / z."""
    start, taps, step = line
    on = np.zeros(x.shape[1], bool)
    on[start : start + taps] = True
    xv = np.fft.ifft(x[:, on], axis=1)  # (X V) / N
    vy = np.fft.fft(y[on], axis=0)  # N (V^-1 Y)
    w = np.exp(-2j * np.pi * step * np.arange(taps) / taps)
    weights = (xv.T[:, :, None] * vy[:, None, :]).reshape(taps, -1)  # (N, rows x columns)
    g = (1.0 / (zs[:, None] - w[None, :])) @ weights
    g = g.reshape(len(zs), x.shape[0], y.shape[1])
    return g + (x[:, ~on] @ y[~on])[None] / zs[:, None, None]


def plant_response(plant: Plant, zs: np.ndarray) -> np.ndarray:
    """P(z) = C (zI - A)^-1 B + D at each z of zs."""
    return freqresp(plant.a, plant.b, plant.c, plant.d, zs)


def loop_h(t: np.ndarray, d_w: float) -> np.ndarray:
    """H = I - (I + D_w T)^-1 T for a loop T from Phi's output to Phi's input."""
    eye = np.eye(t.shape[1])
    return eye - np.linalg.solve(eye + d_w * t, t)


def tap_sum(gain: np.ndarray, n_samples: int, zs: np.ndarray, delays: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """sum_j gain_j z^-delay_j over the chosen taps j of every channel: (len(zs), rows, channels).

    gain has one column (or row block) per internal-model state, ordered channel by channel.
    """
    channels = gain.shape[1] // n_samples
    g = gain.reshape(gain.shape[0], channels, n_samples)[:, :, taps]  # (rows, channels, taps)
    powers = zs[:, None] ** (-delays[None, :])  # (len(zs), taps)
    return np.einsum("rct,zt->zrc", g, powers)
