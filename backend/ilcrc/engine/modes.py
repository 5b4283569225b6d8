"""The closed-loop modes a user reads: the slowest ones, with their frequency and decay.

Below `controller` (a `Design` names its slowest mode) and `analysis` (the report lists them): numpy only.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["closed_loop_modes", "slowest_modes"]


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


def closed_loop_modes(
    feedback: np.ndarray, estimator: np.ndarray, dt: float, n_samples: int, count: int = 6
) -> list[dict[str, Any]]:
    """A design's `count` slowest closed-loop modes, the one definition the analysis, the launch preview and a
    study's `slowest_mode` share: by separation the closed loop's spectrum is the state-feedback poles
    (31)/(37)/(41)/(49) and the estimator's together, so these are `slowest_modes` of both, each with its `part`
    ("feedback" or "estimator") and the trials it needs to decay by 1/e, `decay_trials` = decay_samples / N.

    An estimator mode can be the slowest by far: for Section 3.1 with the paper's default weights the feedback
    poles decay within a trial while an internal-model mode of the estimator near the plant's 25.5 Hz zero pair
    takes about 1300 trials."""
    tagged: list[dict[str, Any]] = [
        {**mode, "part": part, "decay_trials": mode["decay_samples"] / n_samples}
        for part, eigs in (("feedback", feedback), ("estimator", estimator))
        for mode in slowest_modes(eigs, dt, count)
    ]
    return sorted(tagged, key=lambda mode: -mode["abs"])[:count]
