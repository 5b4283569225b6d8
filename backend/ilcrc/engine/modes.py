"""The closed-loop modes a user reads: the slowest ones, with their frequency and decay.

Below `controller` (a `Design` names its slowest mode) and `analysis` (the report lists them): numpy only.
"""

from __future__ import annotations

import numpy as np

__all__ = ["slowest_modes"]


def slowest_modes(eigs: np.ndarray, dt: float, count: int = 6) -> list[dict[str, float]]:
    """The `count` modes of largest |z| (one of each conjugate pair), with frequency in Hz and the
    number of samples for the mode to decay by e (-1 / ln |z|)."""
    upper = eigs[eigs.imag >= -1e-12]
    order = np.argsort(-np.abs(upper))[:count]
    modes = []
    for z in upper[order]:
        radius = float(abs(z))
        modes.append(
            {
                "re": float(z.real),
                "im": float(z.imag),
                "abs": radius,
                "frequency_hz": float(abs(np.angle(z)) / (2 * np.pi * dt)),
                "decay_samples": float(-1.0 / np.log(radius)) if 0 < radius < 1 else float("inf"),
            }
        )
    return modes
