"""What every design ends in: a linear controller from the error e to the plant input u, and the `Design`
record that carries it with the gains by the paper's names and the separated spectra.

  c(i+1) = Ac c(i) + Bc e(i),   u(i) = Cc c(i) + Dc e(i),

with a mask of the controller states that ILC resets between trials. The simulation and the analysis need
nothing else of the scheme.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .internal_model import InternalModel
from .modes import slowest_modes
from .plants import Plant
from .riccati import LqrSolution
from .scheme import Scheme

__all__ = ["Controller", "Design"]


@dataclass(frozen=True, kw_only=True)
class Controller:
    """c+ = a c + b e, u = c c + d e; `reset` marks the states zeroed between ILC trials, `delay_lines`
    where the N-tap delay lines of the internal models (and their estimates) start in c."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    reset: np.ndarray
    delay_lines: tuple[int, ...]


@dataclass(frozen=True, kw_only=True)
class Design:
    """A designed scheme: its controller, the gains by the paper's names, and the separated spectra.

    `feedback` is the matrix of the state-feedback (or output-injection) equivalent system
    (31)/(37)/(41)/(49), `estimator` that of the estimator error; their eigenvalues (computed on first
    use: the simulation does not need them) together are the spectrum of the closed loop (separation).
    In Section 4.2 the "estimator" part is eig(A): the plant itself runs open loop within a trial, only
    x - x_hat is injected. `internal_model` is the real Phi.
    """

    scheme: Scheme
    plant: Plant
    n_samples: int
    controller: Controller
    internal_model: InternalModel
    gains: dict[str, np.ndarray]
    feedback: np.ndarray = field(repr=False)
    estimator: np.ndarray = field(repr=False)
    lqr: dict[str, LqrSolution] = field(repr=False)
    closed_loops: tuple[str | None, str | None] = (None, None)
    """The LQR whose closed loop (A - BK, or its transpose for a dual) `feedback` and `estimator` are: their
    eigenvalues are then that solution's poles when its solver found them, instead of an O(n^3) eig."""

    @cached_property
    def trial_maps(self) -> dict[bytes, object]:
        """The simulation's trial maps of this design's loop, by noise and true plant (`run._LinearSimulation`
        makes them on first use): a design run again does not make them again."""
        return {}

    @cached_property
    def feedback_eigs(self) -> np.ndarray:
        return self._eigs(self.feedback, self.closed_loops[0])

    @cached_property
    def estimator_eigs(self) -> np.ndarray:
        return self._eigs(self.estimator, self.closed_loops[1])

    def _eigs(self, matrix: np.ndarray, lqr: str | None) -> np.ndarray:
        poles = None if lqr is None else self.lqr[lqr].poles
        return np.linalg.eigvals(matrix) if poles is None else poles

    @property
    def eigs(self) -> np.ndarray:
        """The closed-loop spectrum (of the design model), feedback and estimator parts together."""
        return np.concatenate([self.feedback_eigs, self.estimator_eigs])

    def slowest_mode(self) -> dict[str, float]:
        """The closed-loop mode of largest |z|: re, im, abs, frequency_hz, decay_samples (to 1/e) and
        decay_trials (decay_samples / N), as `modes.slowest_modes`."""
        mode = slowest_modes(self.eigs, self.plant.dt, count=1)[0]
        return mode | {"decay_trials": mode["decay_samples"] / self.n_samples}

    def __repr__(self) -> str:
        plant, mode = self.plant, self.slowest_mode()
        solvers = ", ".join(sorted({sol.solver for sol in self.lqr.values()}))
        return (
            f"<Design {self.scheme.key}: plant n={plant.n} m={plant.m} p={plant.p} dt={plant.dt:g}, "
            f"N={self.n_samples}, controller {self.controller.a.shape[0]} states, solvers {solvers}; "
            f"slowest mode {_mode_text(mode)}>"
        )


def _mode_text(mode: dict[str, float]) -> str:
    """|z| = 0.9987 at 0.00 Hz, decays by e in 3.85 trials."""
    return f"|z| = {mode['abs']:.6f} at {mode['frequency_hz']:.2f} Hz, decays by e in {mode['decay_trials']:.3g} trials"
