"""The error's spectrum split into what repeats from trial to trial and what does not.

Over K trials, e_k = ē + ẽ_k with ē the mean of e_k (the repeating part: what a learning controller can
still remove) and ẽ_k what changes from trial to trial (noise, random disturbances, reset errors: no
internal model learns it). Amplitude spectra per channel: |E(f)| = 2 |rfft(x)| / N, the repeating one of ē,
the non-repeating one the rms over k of that of ẽ_k.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["error_spectrum"]


def error_spectrum(e: np.ndarray, dt: float) -> dict[str, Any]:
    """e (K, N, m) of K >= 2 trials: frequencies (Hz), `repeating` and `non_repeating` amplitude spectra
    (m lists of N // 2 + 1), and `repeating_share`, the fraction of the mean square error that repeats
    (per channel: mean(ē²) / mean(e²))."""
    if e.ndim != 3 or e.shape[0] < 2:
        raise ValueError(f"e must be (K >= 2 trials, N, m), got shape {e.shape}")
    n = e.shape[1]
    mean = e.mean(axis=0)
    rest = e - mean
    repeating = 2.0 * np.abs(np.fft.rfft(mean, axis=0)) / n
    non_repeating = 2.0 * np.sqrt(np.mean(np.abs(np.fft.rfft(rest, axis=1)) ** 2, axis=0)) / n
    total = np.mean(e**2, axis=(0, 1))
    share = np.divide(np.mean(mean**2, axis=0), total, out=np.ones_like(total), where=total > 0)
    return {
        "frequency_hz": np.fft.rfftfreq(n, dt).tolist(),
        "repeating": repeating.T.tolist(),
        "non_repeating": non_repeating.T.tolist(),
        "repeating_share": share.tolist(),
    }
