"""The rig's nonlinear elements stepped through one trial of one axis, compiled (numba): per sample a
few floats and a causal convolution, 120 000 axis-samples of a three-axis 200-trial run, where a Python
loop costs tens of microseconds a sample.

Per sample i, with y the true position and u_pre the drive's input (channel c of each; friction pairs input
c with output c):
  encoder    b = q round(y / q) - y                                      (quantisation, step q)
  drive      u_a = clip(clip(u_pre, u_a(i-1) -+ rate dt), -+ limit)      (rate limit, then saturation)
  friction   f = -(coulomb sign(v) + viscous v),  v = (y(i) - y(i-1)) / dt, sign(v) = 0 for |v| <= AT_REST
and the loop sees b on the measurement and a = u_a - u_pre + f after the drive. y(i) and u_pre(i) are the
free response (of the trial's initial state and reference) plus sum_(j <= i) h(i - j) [b(j); a(j)] over the
known inputs and those found, h the loop's impulse responses (h(0) acts only from b to u_pre, through a
current-error term). An element that is off has neutral parameters
(q = 0, rate = limit = inf, coulomb = viscous = 0).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

__all__ = ["AT_REST", "friction", "quantisation", "step_trial"]

AT_REST = 1e-9
"""m/s: an axis slower than this is at rest, no Coulomb force (a y that stays at 0 to rounding, 1e-17 m a
sample, would otherwise meet the full Coulomb force of a random sign)."""


@njit(cache=True)
def friction(coulomb: float, viscous: float, v: Any) -> Any:
    """f = -(coulomb sign(v) + viscous v), no Coulomb force at rest (|v| <= AT_REST): for one velocity or an
    array of them (the kernel steps one sample, the replay takes a trial; `replay.drive`)."""
    return -(coulomb * (np.sign(v) * (np.abs(v) > AT_REST)) + viscous * v)


@njit(cache=True)
def quantisation(step: float, y: Any) -> Any:
    """The encoder's error q round(y / q) - y (step q), for one position or an array of them."""
    return step * np.round(y / step) - y


@njit(cache=True)
def step_trial(
    free: np.ndarray,
    h: np.ndarray,
    known: np.ndarray,
    m: int,
    step: float,
    rate_dt: float,
    limit: float,
    coulomb: float,
    viscous: float,
    dt: float,
    u_last: np.ndarray,
    y_last: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """free (N, m + p): y and u_pre of the free response; h (N, m + p, m + p): h[lag, row, input]; known
    (N, m + p): the known [b, a].
    Returns the inputs the elements add, [b, a] (N, m + p), and the drive's [u_pre, u_a] (N, 2 p); u_last,
    y_last (the drive's output and y before sample 0) are updated in place to their values at N - 1."""
    n, k = free.shape
    p = k - m
    found = np.zeros((n, k))
    total = known.copy()
    drive = np.empty((n, 2 * p))
    vals = np.empty(k)
    for i in range(n):
        for r in range(k):
            acc = free[i, r]
            for j in range(i + 1):
                for c in range(k):
                    acc += h[i - j, r, c] * total[j, c]
            vals[r] = acc
        if step > 0.0:
            for c in range(m):
                found[i, c] = quantisation(step, vals[c])
                total[i, c] += found[i, c]
            for r in range(m, k):
                for c in range(m):
                    vals[r] += h[0, r, c] * found[i, c]
        for c in range(p):
            u = vals[m + c]
            ua = min(max(u, u_last[c] - rate_dt), u_last[c] + rate_dt)
            ua = min(max(ua, -limit), limit)
            v = (vals[c] - y_last[c]) / dt if c < m else 0.0
            found[i, m + c] = ua - u + friction(coulomb, viscous, v)
            total[i, m + c] += found[i, m + c]
            drive[i, c], drive[i, p + c] = u, ua
            u_last[c] = ua
        for c in range(m):
            y_last[c] = vals[c]
    return found, drive
