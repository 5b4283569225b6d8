"""Frequency responses on many points z: of state-space blocks (one complex Schur form), of a plant, of
the equivalent system H from a loop, and of gains read or injected along a delay line's taps."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy import linalg

if TYPE_CHECKING:
    from .plants import Plant

__all__ = ["freqresp", "loop_h", "plant_response", "tap_sum"]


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
