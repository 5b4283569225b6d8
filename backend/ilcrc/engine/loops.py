"""The parts of a per-sample controller (`Stepper`): delay lines kept as rings, and the loop of one structure.

Every internal model (the real Phi and the estimator's copy) is a delay line (`Ring`: the cyclic shift A_w
of eq. (23) moves a head index, B_w adds to the tail tap, C_w reads the head tap); the rest of a structure's
loop (`Loop`) is its plant-sized part (n states) plus the gain rows read through a delay line (a dot product)
and the gain columns injected into one (a vector add). Each structure's own `Loop` lives with its design; a
band-limited internal model, which has no delay line, is stepped by `DenseLoop`. `Loop.form()` writes a loop's
equations as the one record of `stepped_form` (what an export carries).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from .stepped_form import RingForm, SteppedForm

if TYPE_CHECKING:
    from .controller import Design
    from .internal_model import InternalModel

__all__ = ["DenseLoop", "Loop", "LoopState", "Ring", "TwoModelsLoop"]

LoopState = tuple[tuple[tuple[np.ndarray, int], ...], np.ndarray]
"""A copy of a loop's states: each ring's taps and head, then x (`Loop.snapshot`)."""


class Ring:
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
        """gain @ w for a gain prepared by `rows` (np.dot: a third of matmul's time for a matrix-vector product)."""
        return np.dot(rows[:, self._window()], self.flat)

    def inject(self, cols: np.ndarray, s: np.ndarray) -> None:
        """w += gain @ s for a gain prepared by `cols`."""
        self.flat += np.dot(cols[self._window()], s)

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


class Loop(ABC):
    """One structure: its delay lines, its plant-sized state `x` (what ILC resets) and the plant."""

    rings: tuple[Ring, ...]

    def __init__(self, design: Design) -> None:
        p = design.plant
        self.a, self.b, self.c, self.d = p.a, p.b, p.c, p.d
        self.d_w = design.internal_model.d_w
        self.order = design.internal_model.order
        self.n_samples, self.ilc = design.n_samples, design.scheme.mode == "ilc"
        self.x = np.zeros(p.n)

    @abstractmethod
    def step(self, e: np.ndarray) -> np.ndarray:
        """u(i) from e(i); advances every state to i + 1."""

    def reset(self) -> None:
        self.x = np.zeros_like(self.x)

    def reset_mask(self) -> np.ndarray:
        """Which entries of `x` are zeroed between trials: all of the plant-sized part for ILC, none for RC."""
        return np.full(self.x.size, self.ilc)

    def state(self) -> np.ndarray:
        """The state in Design.controller's coordinates: the rings in order, then `x`."""
        return np.concatenate([r.logical() for r in self.rings] + [self.x])

    def snapshot(self) -> LoopState:
        """A copy of every state (the rings' taps and head, x), for `restore`."""
        return tuple((r.taps.copy(), r.head) for r in self.rings), self.x.copy()

    def restore(self, saved: LoopState) -> None:
        """Every state back to `saved` (the rings in place: their flat views stay theirs)."""
        rings, x = saved
        for ring, (taps, head) in zip(self.rings, rings, strict=True):
            ring.taps[...] = taps
            ring.head = head
        self.x = x.copy()

    @abstractmethod
    def mixing_form(self) -> tuple[tuple[RingForm, ...], np.ndarray]:
        """The rings' gains and the mixing matrix of `stepped_form` (its rows and columns in that module's order)."""

    def form(self) -> SteppedForm:
        """This loop's equations as `stepped_form.SteppedForm`."""
        rings, mix = self.mixing_form()
        return SteppedForm(
            n_samples=self.n_samples,
            outputs=self.c.shape[0],
            inputs=self.b.shape[1],
            rings=rings,
            states=self.x.size,
            mix=mix,
            reset=self.reset_mask(),
            resets_between_trials=self.ilc,
        )


class DenseLoop(Loop):
    """A controller without delay lines (the band-limited internal model, docs/design.md 2.1): x is the whole
    state c of Design.controller, u = Cc c + Dc e, c+ = Ac c + Bc e; ILC zeroes its `reset` states."""

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        ctrl = design.controller
        self.rings = ()
        self.x = np.zeros(ctrl.a.shape[0])
        self.mask = ctrl.reset.copy()
        self.mix = np.block([[ctrl.c, ctrl.d], [ctrl.a, ctrl.b]])

    def step(self, e: np.ndarray) -> np.ndarray:
        out = self.mix.dot(np.concatenate([self.x, e]))
        p = out.size - self.x.size
        self.x = out[p:]
        return out[:p]

    def reset(self) -> None:
        self.x = np.where(self.mask, 0.0, self.x)

    def reset_mask(self) -> np.ndarray:
        return self.mask.copy()

    def mixing_form(self) -> tuple[tuple[RingForm, ...], np.ndarray]:
        return (), self.mix.copy()


class TwoModelsLoop(Loop):
    """Sections 3.1 and 3.2: Phi and the estimator's copy of it as two rings, x = the plant part xi_p
    of the estimator xi = [xi_m; xi_p]; gains u = -K xi and the estimator's injection (sign) Lo s."""

    lo_sign: float

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi, self.est = Ring(design.internal_model), Ring(design.internal_model)
        self.rings = (self.phi, self.est)
        k, lo = -design.gains["K"], self.lo_sign * design.gains["Lo"]
        self.read, self.inject = k[:, : self.order], lo[: self.order]
        self.k_m, self.k_p = self.est.rows(self.read), k[:, self.order :]
        self.lo_m, self.lo_p = self.est.cols(self.inject), lo[self.order :]
        self.mix = self.mixing()

    @abstractmethod
    def mixing(self) -> np.ndarray:
        """The sample's small signals and next x as one matrix on w = [K_m xi_m; x; e; Phi's output; the
        estimator copy's output] (`combine`): one product a sample instead of a dozen small ones."""

    @abstractmethod
    def stepped_rows(self) -> tuple[np.ndarray, ...]:
        """Rows on w of u, Phi's tail, the estimator copy's tail, the signal injected into it, and x+."""

    def mixing_form(self) -> tuple[tuple[RingForm, ...], np.ndarray]:
        """w is already the form's column order: [read by the copy; x; e; Phi's output; the copy's output]."""
        c = self.phi.channels
        phi = RingForm(name="phi", channels=c, read=np.zeros((0, self.order)), inject=np.zeros((self.order, 0)))
        est = RingForm(name="estimator", channels=c, read=self.read.copy(), inject=self.inject.copy())
        return (phi, est), np.vstack(self.stepped_rows())

    def combine(self, e: np.ndarray) -> np.ndarray:
        """`mix` @ w for this sample (before any ring shifts)."""
        w = np.concatenate([self.est.read(self.k_m), self.x, e, self.phi.output(), self.est.output()])
        return self.mix.dot(w)
