"""Simulation of `trials` trials of a closed loop by its exact trial-to-trial (lifted) map.

Within a trial the loop is LTI, so with the state s carried into the trial (ILC: the internal
models, plant parts reset to zero; RC: everything, no reset), the trial's outputs and the state
carried out are affine in s and in that trial's noise:
  out_k = O s_k + out_aff + T n_k,     s_{k+1} = Phi s_k + z_aff + W n_k     (cf. (4), (8)).
O, Phi, T, W are built once per run (O(N (n_z)^2) work plus a matrix power); each trial is then a
few matrix-vector products. Agrees with the plain time-stepped loop to rounding (see tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoop
from .errors import SimulationError

__all__ = ["TrialMap", "trial_map"]

_DIVERGED = 1e150


@dataclass(frozen=True)
class TrialMap:
    """The affine trial-to-trial map of a closed loop over N samples (see the module docstring)."""

    carried: np.ndarray  # indices of the states carried from trial to trial
    phi: np.ndarray  # (nJ, nJ)
    obs: np.ndarray  # (N q, nJ)
    z_aff: np.ndarray  # (nJ,)
    out_aff: np.ndarray  # (N q,)
    toeplitz: np.ndarray | None  # (N q, N m) noise to outputs
    w_noise: np.ndarray | None  # (nJ, N m) noise to the carried state
    n_samples: int
    q: int

    def advance(self, s: np.ndarray, noise: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One trial from carried state s: (outputs (N, q), next carried state)."""
        out = self.obs @ s + self.out_aff
        s_next = self.phi @ s + self.z_aff
        if noise is not None:
            flat = noise.reshape(-1)
            out = out + self.toeplitz @ flat
            s_next = s_next + self.w_noise @ flat
        if not (np.all(np.isfinite(s_next)) and np.max(np.abs(s_next), initial=0.0) < _DIVERGED):
            raise SimulationError("", "the closed loop diverged (states beyond 1e150)")
        return out.reshape(self.n_samples, self.q), s_next


def trial_map(loop: ClosedLoop, exogenous: np.ndarray, *, ilc: bool, noise: bool) -> TrialMap:
    """Lifted map of `loop` over one trial with the periodic exogenous input w (N, m + p).

    ilc: the states in loop.reset are zeroed at the start of every trial (else nothing is reset).
    noise: also build the maps of the per-trial measurement noise.
    """
    n_samples = exogenous.shape[0]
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
    phi = power[np.ix_(carried, carried)]
    # response to the periodic reference/disturbance from a zero state
    z = np.zeros(loop.order)
    out_aff = np.empty((n_samples, q))
    for i in range(n_samples):
        out_aff[i] = loop.c @ z + loop.dw @ exogenous[i]
        z = a @ z + loop.bw @ exogenous[i]
    toeplitz = w_noise = None
    if noise:
        m = loop.bn.shape[1]
        markov = np.concatenate([loop.dn[None], rows[:-1] @ loop.bn])  # (N, q, m): h_0 = dn, h_j = c a^(j-1) bn
        toeplitz = np.zeros((n_samples, q, n_samples, m))
        for j in range(n_samples):
            toeplitz[j:, :, j, :] = markov[: n_samples - j]
        toeplitz = toeplitz.reshape(n_samples * q, n_samples * m)
        w_noise = np.empty((loop.order, n_samples, m))
        v = loop.bn
        for j in range(n_samples - 1, -1, -1):
            w_noise[:, j, :] = v
            v = a @ v
        w_noise = w_noise[carried].reshape(carried.size, n_samples * m)
    return TrialMap(
        carried, phi, obs, z[carried], out_aff.reshape(-1), toeplitz, w_noise, n_samples, q
    )
