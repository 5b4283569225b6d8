"""Pick-and-place references of the gantry rig (Section 5), generated analytically for any N.

Timings are fractions of the 2 s cycle, so the same motion is produced at 100 Hz (N = 200)
and at 1 kHz (N = 2000). Every reference starts at 0 and rests at 0 for the last samples,
as condition (22) asks.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AXES", "pick_and_place", "satisfies_condition_22"]

AXES = ("x", "y", "z")


def _quintic(tau: np.ndarray) -> np.ndarray:
    """Minimum-jerk step 0 -> 1 on tau in [0, 1] (zero velocity and acceleration at both ends)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def _raised_cosine(t: np.ndarray, start: float, stop: float, height: float) -> np.ndarray:
    """0 -> height -> 0 on [start, stop], zero outside."""
    inside = (t >= start) & (t <= stop)
    return np.where(inside, 0.5 * height * (1.0 - np.cos(2.0 * np.pi * (t - start) / (stop - start))), 0.0)


def pick_and_place(axis: str, n_samples: int) -> np.ndarray:
    """Reference of one axis over one cycle, shape (n_samples,), in metres.

    x: smooth rise 0 -> 0.0359 reached at 61 % of the cycle (1.22 s of 2 s), back at 0 by 98.5 % (1.97 s).
    y: raised cosine 0 -> 0.150 at mid-cycle (1.0 s) -> 0, on [1.5 %, 98.5 %] of the cycle.
    z: two 10 mm lifts peaking at 25 % (0.5 s, pick) and 75 % (1.5 s, place on the conveyor).
    """
    if n_samples < 10:
        raise ValueError(f"a pick-and-place cycle needs at least 10 samples, got {n_samples}")
    t = 2.0 * np.arange(n_samples) / n_samples  # the cycle mapped onto [0, 2) "rig seconds"
    if axis == "x":
        rise = _quintic(t / 1.22)
        fall = 1.0 - _quintic((t - 1.22) / (1.97 - 1.22))
        return 0.0359 * np.where(t <= 1.22, rise, fall)
    if axis == "y":
        return _raised_cosine(t, 0.03, 1.97, 0.150)
    if axis == "z":
        return _raised_cosine(t, 0.2, 0.8, 0.010) + _raised_cosine(t, 1.2, 1.8, 0.010)
    raise ValueError(f"unknown axis {axis!r}; expected one of {AXES}")


def satisfies_condition_22(reference: np.ndarray, rest: int = 2, atol: float = 1e-12) -> bool:
    """Condition (22): r(0) = 0 and r(N-1-i) = 0 for i = 0..rest (reference of shape (N, m) or (N,))."""
    ref = np.atleast_2d(np.asarray(reference).T).T
    return bool(np.all(np.abs(ref[0]) <= atol) and np.all(np.abs(ref[-1 - rest :]) <= atol))
