"""Simulation of `trials` trials of a closed loop by its exact trial-to-trial (lifted) map.

Within a trial the loop is LTI, so with the state s carried into the trial (ILC: the internal
models, plant parts reset to zero; RC: everything, no reset), the trial's outputs and the state
carried out are affine in s and in that trial's noise:
  out_k = O s_k + out_aff + T n_k,     s_{k+1} = Phi s_k + z_aff + W n_k     (cf. (4), (8)).
O, Phi, T, W depend on the loop only (`LoopMap`, O(N n_z^2) work plus a matrix power) and are shared
by axes with the same loop; out_aff, z_aff are the response to one axis's reference and
disturbance (`TrialMap`). Each trial is then a few matrix-vector products. Agrees with the plain
time-stepped loop to rounding (tests/engine/test_simulation.py).

The matrix power costs O(n_z^3 log N): `run` uses `delay_lines` (O(N log N) a trial) and keeps this map
for loops without delay lines; the trial-map analysis (`lifted.trial_to_trial`) needs Phi itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .errors import SimulationError

__all__ = ["LoopMap", "TrialMap", "check_bounded", "loop_map"]

_DIVERGED = 1e150


def check_bounded(states: np.ndarray, first: int = 0) -> None:
    """SimulationError when a carried state (a row of `states`, the state after each trial from trial
    `first` on) is not finite or beyond 1e150 (a diverging loop); it names the trial when `states` has rows."""
    flat = np.atleast_2d(states)
    with np.errstate(invalid="ignore"):
        bad = ~(np.all(np.isfinite(flat), axis=1) & (np.max(np.abs(flat), axis=1, initial=0.0) < _DIVERGED))
    if np.any(bad):
        where = f"trial {first + int(np.argmax(bad)) + 1}: " if np.ndim(states) > 1 else ""
        raise SimulationError("", where + "the closed loop diverged (states beyond 1e150)")


@dataclass(frozen=True)
class LoopMap:
    """The linear part of the trial-to-trial map of a closed loop over N samples."""

    method = "lifted"

    loop: ClosedLoop
    carried: np.ndarray  # indices of the states carried from trial to trial
    phi: np.ndarray  # (nJ, nJ)
    obs: np.ndarray  # (N q, nJ)
    toeplitz: np.ndarray | None  # (N q, N m) noise to outputs
    w_noise: np.ndarray | None  # (nJ, N m) noise to the carried state
    n_samples: int

    @property
    def q(self) -> int:
        return self.loop.c.shape[0]

    def with_input(self, exogenous: np.ndarray) -> TrialMap:
        """The affine map for the periodic exogenous input w = [r, d] of shape (N, m + p)."""
        loop = self.loop
        z = np.zeros(loop.order)
        out_aff = np.empty((self.n_samples, self.q))
        for i in range(self.n_samples):
            out_aff[i] = loop.c @ z + loop.dw @ exogenous[i]
            z = loop.a @ z + loop.bw @ exogenous[i]
        return TrialMap(self, z[self.carried], out_aff.reshape(-1))


@dataclass(frozen=True)
class TrialMap:
    """A LoopMap with the response to one axis's reference and disturbance."""

    lifted: LoopMap
    z_aff: np.ndarray  # (nJ,)
    out_aff: np.ndarray  # (N q,)

    def advance(self, s: np.ndarray, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One trial from carried state s: (outputs (N, q), next carried state)."""
        out, s_next = self._step(s, noise)
        check_bounded(s_next)
        return out, s_next

    def trials(self, s: np.ndarray, count: int, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """`count` trials from s, noise (count, N, .) or None: (outputs (count, N, q), states after each)."""
        outs, states = np.empty((count, self.lifted.n_samples, self.lifted.q)), np.empty((count, s.size))
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(count):
                outs[k], s = self._step(s, None if noise is None else noise[k])
                states[k] = s
        return outs, states

    def _step(self, s: np.ndarray, noise: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        lm = self.lifted
        out = lm.obs @ s + self.out_aff
        s_next = lm.phi @ s + self.z_aff
        if noise is not None:
            flat = noise.reshape(-1)
            out = out + lm.toeplitz @ flat
            s_next = s_next + lm.w_noise @ flat
        return out.reshape(lm.n_samples, lm.q), s_next


def loop_map(loop: ClosedLoop, n_samples: int, *, ilc: bool, noise: bool) -> LoopMap:
    """Lifted map of `loop` over N = n_samples samples.

    ilc: the states in loop.reset are zeroed at the start of every trial (else nothing is reset).
    noise: also build the maps of the per-trial measurement noise.
    """
    a = loop.a
    carried = np.flatnonzero(~loop.reset) if ilc else np.arange(loop.order)
    q = loop.c.shape[0]
    # O: rows c a^i restricted to the carried columns
    rows = np.empty((n_samples, q, loop.order))
    rows[0] = loop.c
    for i in range(1, n_samples):
        rows[i] = rows[i - 1] @ a
    obs = rows[:, :, carried].reshape(n_samples * q, carried.size)
    with np.errstate(over="ignore", invalid="ignore"):
        power = np.linalg.matrix_power(a, n_samples)
    if not np.all(np.isfinite(power)):
        raise SimulationError("", "the closed loop diverges within one trial (a^N overflows)")
    toeplitz: np.ndarray | None = None
    w_noise: np.ndarray | None = None
    if noise:
        m = loop.bn.shape[1]
        markov = np.concatenate([loop.dn[None], rows[:-1] @ loop.bn])  # (N, q, m): h_0 = dn, h_j = c a^(j-1) bn
        blocks = np.zeros((n_samples, q, n_samples, m))
        for j in range(n_samples):
            blocks[j:, :, j, :] = markov[: n_samples - j]
        toeplitz = blocks.reshape(n_samples * q, n_samples * m)
        columns = np.empty((loop.order, n_samples, m))
        v = loop.bn
        for j in range(n_samples - 1, -1, -1):
            columns[:, j, :] = v
            v = a @ v
        w_noise = columns[carried].reshape(carried.size, n_samples * m)
    return LoopMap(loop, carried, power[np.ix_(carried, carried)], obs, toeplitz, w_noise, n_samples)
