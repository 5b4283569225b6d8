"""The zero-phase low-pass Q-filter of the baselines: a symmetric FIR q_j = q_-j, j = -M..M (Hamming-windowed
sinc, `scipy.signal.firwin`, unit DC gain), M = ceil(1 / (cut-off x dt)) samples (one period of the cut-off).

ILC applies it to a whole trial as the banded symmetric Toeplitz matrix Q (samples beyond the trial's ends taken
as zero); the plug-in RC applies it inside its delay line, where z^-N Q(z) is causal (`plug_in_rc`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["fir", "half_width", "lifted_q", "response"]


def half_width(cutoff_hz: float, dt: float) -> int:
    """M = ceil(1 / (cut-off x dt)): one period of the cut-off, in samples."""
    return int(np.ceil(1.0 / (cutoff_hz * dt)))


def fir(cutoff_hz: float, dt: float) -> np.ndarray:
    """The taps q_-M .. q_M (2M + 1 of them) for a cut-off below the Nyquist frequency 1 / (2 dt)."""
    from scipy import signal  # here, not at the top: 0.5 s to import (scipy.stats with it)

    half = half_width(cutoff_hz, dt)
    return np.asarray(signal.firwin(2 * half + 1, cutoff_hz, fs=1.0 / dt), dtype=float)


def lifted_q(taps: np.ndarray, samples: int, channels: int) -> np.ndarray:
    """Q on a signal of `samples` samples of `channels` channels, sample-major ((samples channels)^2):
    (Q u)(i) = sum_j q_j u(i + j)."""
    half = taps.size // 2
    offsets = np.arange(samples)[None, :] - np.arange(samples)[:, None]  # j = column - row
    inside = np.abs(offsets) <= half
    band = np.where(inside, taps[np.clip(offsets + half, 0, taps.size - 1)], 0.0)
    return np.kron(band, np.eye(channels))


def response(taps: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """Q(z) = sum_j q_j z^j at the points zs (real on the unit circle: zero phase)."""
    half = taps.size // 2
    return np.sum(taps[None, :] * zs[:, None] ** (np.arange(taps.size) - half)[None, :], axis=1)
