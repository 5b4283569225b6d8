"""A per-sample controller for a rig: `step(e) -> u`, the designed controller run one sample at a time.

    c(i+1) = Ac c(i) + Bc e(i),   u(i) = Cc c(i) + Dc e(i)      (Design.controller)

`end_trial()` zeroes the states ILC resets between trials (plant parts of the estimator); the
internal models carry over. It reproduces the simulation's u to rounding (tests/engine/test_stepper.py).
Dense matrices: O((N p + n)^2) per sample; see bench/engine.py for its latency.
"""

from __future__ import annotations

import numpy as np

from .design import Design

__all__ = ["Stepper"]


class Stepper:
    """Runs `design`'s controller sample by sample; e and u are 1-D arrays of m and p entries."""

    def __init__(self, design: Design) -> None:
        ctrl = design.controller
        self._a, self._b, self._c, self._d = (np.ascontiguousarray(x) for x in (ctrl.a, ctrl.b, ctrl.c, ctrl.d))
        self._keep = ~ctrl.reset
        self._ilc = design.scheme.mode == "ilc"
        self.state = np.zeros(ctrl.a.shape[0])

    def step(self, e: np.ndarray) -> np.ndarray:
        """u(i) from e(i); advances the controller state to i + 1."""
        u = self._c @ self.state + self._d @ e
        self.state = self._a @ self.state + self._b @ e
        return u

    def end_trial(self) -> None:
        """Between ILC trials: zero the reset states (no-op for RC, whose periods run on)."""
        if self._ilc:
            self.state = self.state * self._keep
