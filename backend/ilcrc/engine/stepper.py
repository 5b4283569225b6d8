"""A per-sample controller for a rig: `step(e) -> u`, the designed controller run one sample at a time.

It runs each structure's loop (`structures`, built of `loops.Ring` and `loops.Loop`), the equations of
docs/design.md (sections 3.1-3.4, "as stepped") in their own coordinates rather than the dense
Design.controller: every internal model is a
delay line whose shift moves a head index. Cost per sample: O(N channels + n^2) instead of the dense
O((N p + n)^2). A band-limited internal model (section 2.1) has no delay line: its small controller is stepped
densely (`loops.DenseLoop`).

`end_trial()` zeroes the states ILC resets between trials (the plant part; the internal models carry
over); RC never resets. It reproduces the simulation's u to rounding (tests/engine/test_stepper.py).
`form()` is the same controller as one record (`stepped_form`), which the exports write out.
"""

from __future__ import annotations

import math

import numpy as np

from .controller import Design
from .errors import SpecError
from .loops import DenseLoop, Loop, LoopState
from .stepped_form import SteppedForm
from .structures import structure_of

__all__ = ["Stepper"]


class Stepper:
    """Runs `design`'s controller sample by sample; e and u are 1-D arrays of m and p entries."""

    def __init__(self, design: Design) -> None:
        scheme = design.scheme
        self._loop: Loop
        if design.internal_model.harmonics is not None:
            self._loop = DenseLoop(design)
        else:
            self._loop = structure_of(scheme.mode, scheme.models).loop(design)
        self._ilc = scheme.mode == "ilc"
        self._shape = (design.plant.m,)

    def step(self, e: np.ndarray) -> np.ndarray:
        """u(i) from e(i); advances the controller state to i + 1. An e that is not m finite numbers (a rig's
        dropped or saturated reading) raises SpecError under "e" and leaves the state as it was: a NaN would stay
        in the internal models' memory for good."""
        if getattr(e, "shape", None) != self._shape or not all(map(math.isfinite, e)):
            e = self._checked(e)
        return self._loop.step(e)

    def _checked(self, e: object) -> np.ndarray:
        """e as a float array of shape (m,), or SpecError saying what it is instead."""
        try:
            value = np.asarray(e, dtype=float)
        except (TypeError, ValueError):
            raise SpecError("e", f"the error sample must be {self._shape[0]} numbers, got {e!r}") from None
        if value.shape != self._shape:
            raise SpecError("e", f"the error sample must have shape {self._shape}, got {value.shape}")
        if not np.all(np.isfinite(value)):
            raise SpecError("e", f"the error sample has a non-finite entry: {value.tolist()}")
        return value

    def end_trial(self) -> None:
        """Between ILC trials: zero the plant part (no-op for RC, whose periods run on)."""
        if self._ilc:
            self._loop.reset()

    def snapshot(self) -> LoopState:
        """A copy of the controller's state, for `restore` (a trial that a rig abandons leaves no trace)."""
        return self._loop.snapshot()

    def restore(self, saved: LoopState) -> None:
        """The state `snapshot` took, back."""
        self._loop.restore(saved)

    @property
    def state(self) -> np.ndarray:
        """The controller state c of Design.controller (a copy, O(N p + n): for inspection, not per sample)."""
        return self._loop.state()

    def form(self) -> SteppedForm:
        """The controller as `stepped_form.SteppedForm`: its rings' gains, the mixing matrix and the reset mask."""
        return self._loop.form()
