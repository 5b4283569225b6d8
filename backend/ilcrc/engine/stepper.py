"""A per-sample controller for a rig: `step(e) -> u`, the designed controller run one sample at a time.

It runs the equations of DESIGN.md (Sections 3.1, 3.2, 4.1, 4.2) in their own coordinates rather
than the dense Design.controller: every internal model (the real Phi and the estimator's copy) is
a delay line (`_Ring`: the cyclic shift A_w of eq. (23) moves a head index, B_w adds to the tail tap,
C_w reads the head tap), and the rest is the plant-sized part (n states) plus the gain rows read
through a delay line (a dot product) and the gain columns injected into one (a vector add). Cost
per sample: O(N channels + n^2) instead of the dense O((N p + n)^2).

`end_trial()` zeroes the states ILC resets between trials (the plant part; the internal models carry
over); RC never resets. It reproduces the simulation's u to rounding (tests/engine/test_stepper.py).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .design import Design
from .internal_model import InternalModel

__all__ = ["Stepper"]


class _Ring:
    """The states of I_c (x) {A_w, B_w, C_w} as c delay lines of N taps sharing one head index.

    Logical tap j of channel i (entry i N + j of the dense state) is `taps[(head + j) % N, i]`:
    channels interleaved, so that `flat` (the taps as one contiguous vector) meets a gain in one
    matrix-vector product. Gains along the taps are stored twice over (2N c entries), so that,
    whatever the head, the part aligned with `flat` is the contiguous slice `_window()`.
    """

    def __init__(self, im: InternalModel) -> None:
        self.n, self.channels = im.n_samples, im.channels
        self.taps = np.zeros((self.n, self.channels))
        self.flat = self.taps.reshape(-1)
        self.head = 0

    def rows(self, gain: np.ndarray) -> np.ndarray:
        """A (r, c N) gain acting on the dense state, as (r, 2N c) for `read`."""
        g = gain.reshape(gain.shape[0], self.channels, self.n).transpose(0, 2, 1)
        return np.concatenate([g, g], axis=1).reshape(gain.shape[0], -1)

    def cols(self, gain: np.ndarray) -> np.ndarray:
        """A (c N, k) gain into the dense state, as (2N c, k) for `inject`."""
        g = gain.reshape(self.channels, self.n, gain.shape[1]).transpose(1, 0, 2)
        return np.concatenate([g, g], axis=0).reshape(-1, gain.shape[1])

    def _window(self) -> slice:
        return slice((self.n - self.head) * self.channels, (2 * self.n - self.head) * self.channels)

    def read(self, rows: np.ndarray) -> np.ndarray:
        """gain @ w for a gain prepared by `rows`."""
        return rows[:, self._window()] @ self.flat

    def inject(self, cols: np.ndarray, s: np.ndarray) -> None:
        """w += gain @ s for a gain prepared by `cols`."""
        self.flat += cols[self._window()] @ s

    def output(self) -> np.ndarray:
        """C_w w: the head tap of each channel (a view: use it before the next `shift`)."""
        return self.taps[self.head]

    def shift(self, tail: np.ndarray | None = None) -> None:
        """w <- A_w w + B_w tail: the head tap becomes the tail (plus `tail`), the head moves on."""
        if tail is not None:
            self.taps[self.head] += tail
        self.head = (self.head + 1) % self.n

    def logical(self) -> np.ndarray:
        """The dense state (channel by channel, tap 0 first)."""
        return np.roll(self.taps, -self.head, axis=0).T.ravel()


class _Loop(ABC):
    """One structure: its delay lines, its plant-sized state `x` (what ILC resets) and the plant."""

    rings: tuple[_Ring, ...]

    def __init__(self, design: Design) -> None:
        p = design.plant
        self.a, self.b, self.c, self.d = p.a, p.b, p.c, p.d
        self.d_w = design.internal_model.d_w
        self.order = design.internal_model.order
        self.x = np.zeros(p.n)

    @abstractmethod
    def step(self, e: np.ndarray) -> np.ndarray:
        """u(i) from e(i); advances every state to i + 1."""

    def reset(self) -> None:
        self.x = np.zeros_like(self.x)

    def state(self) -> np.ndarray:
        """The state in Design.controller's coordinates: the rings in order, then `x`."""
        return np.concatenate([r.logical() for r in self.rings] + [self.x])


class _TwoModels(_Loop):
    """Sections 3.1 and 3.2: Phi and the estimator's copy of it as two rings, x = the plant part xi_p
    of the estimator xi = [xi_m; xi_p]; gains u = -K xi and the estimator's injection (sign) Lo s."""

    lo_sign: float

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi, self.est = _Ring(design.internal_model), _Ring(design.internal_model)
        self.rings = (self.phi, self.est)
        k, lo = -design.gains["K"], self.lo_sign * design.gains["Lo"]
        self.k_m, self.k_p = self.est.rows(k[:, : self.order]), k[:, self.order :]
        self.lo_m, self.lo_p = self.est.cols(lo[: self.order]), lo[self.order :]


class _IlcTwoModels(_TwoModels):
    """Section 3.1, Phi = w:  u~ = -K xi;  u = C_l w + D_l u~;  w+ = A_l w + B_l u~;
    xi+ = Aa xi + Ba u~ - Lo s,  s = Ca xi + Da u~ + e = D u^ + C xi_p + e,  u^ = C_l xi_m + D_l u~
    (Aa xi + Ba u~: xi_m shifts in u~, xi_p+ = A xi_p + B u^).
    """

    lo_sign = -1.0

    def step(self, e: np.ndarray) -> np.ndarray:
        ut = self.est.read(self.k_m) + self.k_p @ self.x
        u = self.phi.output() + self.d_w * ut
        uhat = self.est.output() + self.d_w * ut
        s = self.d @ uhat + self.c @ self.x + e
        self.phi.shift(ut)
        self.est.shift(ut)
        self.est.inject(self.lo_m, s)
        self.x = self.a @ self.x + self.b @ uhat + self.lo_p @ s
        return u


class _RcTwoModels(_TwoModels):
    """Section 3.2, Phi = x_r:  v = C_r x_r + D_r e;  x_r+ = A_r x_r + B_r e;  u = -K xi;
    xi+ = Aa xi + Ba u + Lo s,  s = v - Cv xi + D_r D u = v - C_r xi_m + D_r y^,  y^ = C xi_p + D u
    (Aa xi + Ba u: xi_m shifts in -y^, xi_p+ = A xi_p + B u).
    """

    lo_sign = 1.0

    def step(self, e: np.ndarray) -> np.ndarray:
        u = self.est.read(self.k_m) + self.k_p @ self.x
        yhat = self.c @ self.x + self.d @ u
        s = self.phi.output() + self.d_w * e - self.est.output() + self.d_w * yhat
        self.phi.shift(e)
        self.est.shift(-yhat)
        self.est.inject(self.lo_m, s)
        self.x = self.a @ self.x + self.b @ u + self.lo_p @ s
        return u


class _RcOneModel(_Loop):
    """Section 4.1, x = x_hat, ring Phi (x_r):
    u = K_r x_r + K x_hat;  x_r+ = A_r x_r + B_r e;  x_hat+ = A x_hat + B u - Lp (e + C x_hat + D u).
    """

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi = _Ring(design.internal_model)
        self.rings = (self.phi,)
        self.k_r, self.k_p, self.l_p = self.phi.rows(design.gains["Kr"]), design.gains["K"], design.gains["Lp"]

    def step(self, e: np.ndarray) -> np.ndarray:
        u = self.phi.read(self.k_r) + self.k_p @ self.x
        self.phi.shift(e)
        self.x = self.a @ self.x + self.b @ u - self.l_p @ (e + self.c @ self.x + self.d @ u)
        return u


class _IlcOneModel(_Loop):
    """Section 4.2, x = x_hat, ring x_l: u~ = (I - D D_l)^-1 (e + C x_hat);  u = C_l x_l + D_l u~;
    x_l+ = A_l x_l + L_l u~;  x_hat+ = A x_hat + (B D_l - L'_l) u~.
    """

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi = _Ring(design.internal_model)
        self.rings = (self.phi,)
        self.mi = np.linalg.inv(np.eye(self.d.shape[0]) - self.d_w * self.d)
        self.l_l = self.phi.cols(design.gains["L_l"])
        self.bx = self.d_w * self.b - design.gains["L'_l"]

    def step(self, e: np.ndarray) -> np.ndarray:
        ut = self.mi @ (e + self.c @ self.x)
        u = self.phi.output() + self.d_w * ut
        self.phi.shift()
        self.phi.inject(self.l_l, ut)
        self.x = self.a @ self.x + self.bx @ ut
        return u


_STRUCTURES: dict[tuple[str, int], type[_Loop]] = {
    ("ilc", 2): _IlcTwoModels,
    ("rc", 2): _RcTwoModels,
    ("rc", 1): _RcOneModel,
    ("ilc", 1): _IlcOneModel,
}


class Stepper:
    """Runs `design`'s controller sample by sample; e and u are 1-D arrays of m and p entries."""

    def __init__(self, design: Design) -> None:
        scheme = design.scheme
        self._loop = _STRUCTURES[(scheme.mode, scheme.models)](design)
        self._ilc = scheme.mode == "ilc"

    def step(self, e: np.ndarray) -> np.ndarray:
        """u(i) from e(i); advances the controller state to i + 1."""
        return self._loop.step(e)

    def end_trial(self) -> None:
        """Between ILC trials: zero the plant part (no-op for RC, whose periods run on)."""
        if self._ilc:
            self._loop.reset()

    @property
    def state(self) -> np.ndarray:
        """The controller state c of Design.controller (a copy, O(N p + n): for inspection, not per sample)."""
        return self._loop.state()
