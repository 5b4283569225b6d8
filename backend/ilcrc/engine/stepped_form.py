"""The designed controller in the structured form the `Stepper` steps, as one record for an export (JSON, MAT, C99).

Every structure of docs/design.md (sections 3.1-3.4) is, per sample, a few delay lines (the internal models of
(24), as rings), a small state x (the plant-sized part, or the whole controller of a band-limited model) and one
constant matrix that mixes what the sample reads. With K rings, ring k holding c_k channels of N taps (w_k[i, j]:
tap j of channel i, tap 0 the delay line's output C_w w), h_k rows read along its taps and g_k signals injected
into them, the step from e(i) to u(i) is

    eta_k = R_k vec(w_k)                                    (h_k values: a gain along the taps, e.g. -K_m xi_m)
    o_k   = w_k[:, 0]                                        (c_k values: C_w of each channel)
    [u; t_1 .. t_K; g_1 .. g_K; x+] = M [eta_1 .. eta_K; x; e; o_1 .. o_K]
    w_k  <- A_w w_k + B_w t_k                                (the shift of (24): tap j <- j + 1, N-1 <- 0 + t_k)
    w_k  <- w_k + unvec(J_k g_k)                             (gain columns into the shifted taps, e.g. -Lo_m s)
    x    <- x+

with vec the controller's own state order (channel i's tap j at i N + j: `Design.controller`'s coordinates), so
R_k (h_k, c_k N) and J_k (c_k N, g_k) are blocks of the dense gains. Between ILC trials x[reset] <- 0 (the plant
part of the estimator, docs/design.md 3.5); the rings always carry over. Everything starts at zero. A band-limited
internal model (section 2.1) has no delay line: K = 0 and x is the whole controller, M = [[Cc, Dc], [Ac, Bc]].

The cost per sample is that of the `Stepper`: O(N (h + g) channels + size(M)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RingForm", "SteppedForm"]


@dataclass(frozen=True, kw_only=True)
class RingForm:
    """One ring: `channels` delay lines of N taps sharing a head; `read` (h, channels N) the gain rows along its
    taps, `inject` (channels N, g) the gain columns into them (either may have no rows or columns)."""

    name: str
    channels: int
    read: np.ndarray
    inject: np.ndarray


@dataclass(frozen=True, kw_only=True)
class SteppedForm:
    """A controller from e (m) to u (p) as the module's step: rings, a small state of `states` entries, the mixing
    matrix `mix` (rows [u; tails; injected signals; x+], columns [reads; x; e; ring outputs]) and the `reset` mask
    of x, applied between trials when `resets_between_trials` (ILC)."""

    n_samples: int
    outputs: int
    inputs: int
    rings: tuple[RingForm, ...]
    states: int
    mix: np.ndarray
    reset: np.ndarray
    resets_between_trials: bool

    def __post_init__(self) -> None:
        rows = self.inputs + sum(r.channels + r.inject.shape[1] for r in self.rings) + self.states
        cols = sum(r.read.shape[0] + r.channels for r in self.rings) + self.states + self.outputs
        if self.mix.shape != (rows, cols):
            raise ValueError(f"the mixing matrix is {self.mix.shape}, its rings and states need {(rows, cols)}")
        if self.reset.shape != (self.states,):
            raise ValueError(f"the reset mask has {self.reset.shape} entries, the state {self.states}")

    def row_blocks(self) -> dict[str, tuple[int, int]]:
        """[start, stop) of each block of `mix`'s rows: "u", "tail_<ring>", "inject_<ring>", "x_next"."""
        sizes = [("u", self.inputs)]
        sizes += [(f"tail_{r.name}", r.channels) for r in self.rings]
        sizes += [(f"inject_{r.name}", r.inject.shape[1]) for r in self.rings]
        return _blocks([*sizes, ("x_next", self.states)])

    def column_blocks(self) -> dict[str, tuple[int, int]]:
        """[start, stop) of each block of `mix`'s columns: "read_<ring>", "x", "e", "output_<ring>"."""
        sizes = [(f"read_{r.name}", r.read.shape[0]) for r in self.rings]
        sizes += [("x", self.states), ("e", self.outputs)]
        sizes += [(f"output_{r.name}", r.channels) for r in self.rings]
        return _blocks(sizes)


def _blocks(sizes: list[tuple[str, int]]) -> dict[str, tuple[int, int]]:
    out, start = {}, 0
    for name, size in sizes:
        out[name] = (start, start + size)
        start += size
    return out
