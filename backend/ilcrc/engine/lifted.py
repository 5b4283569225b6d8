"""Lifted (trial-domain) views: the plant matrix G of (5), the classical update (7)-(9), and the
trial-to-trial map of a designed ILC loop (the state carried from one trial to the next)."""

from __future__ import annotations

import numpy as np

from .closed_loop import ClosedLoop
from .errors import DesignError
from .plants import Plant
from .simulate import loop_map

__all__ = ["classical_update", "lifted_plant", "relative_degree", "trial_to_trial"]

_ZERO_MARKOV = 1e-12
"""A Markov parameter C A^(j-1) B is zero when its norm is below this fraction of ||C|| ||A^(j-1)|| ||B||, the
size its rounding scales with (D: of ||C|| ||B||)."""
_UNOBSERVABLE = 1e-9
"""A mode v of Phi is invisible in the error when ||O_e v|| <= this times ||O_e||_2 ||v||."""


def lifted_plant(plant: Plant, n_samples: int) -> np.ndarray:
    """G of (5): (N m, N p) lower block-triangular Toeplitz of D, CB, CAB, ..., CA^(N-2)B."""
    m, p = plant.m, plant.p
    markov = np.empty((n_samples, m, p))
    markov[0] = plant.d
    ab = plant.b
    for j in range(1, n_samples):
        markov[j] = plant.c @ ab
        ab = plant.a @ ab
    g = np.zeros((n_samples, m, n_samples, p))
    for j in range(n_samples):
        g[j:, :, j, :] = markov[: n_samples - j]
    return g.reshape(n_samples * m, n_samples * p)


def relative_degree(plant: Plant, n_samples: int) -> int:
    """d, the index of the first Markov parameter D, CB, CAB, ... (first block column of G) that is not zero.

    Each C A^(j-1) B is judged against its own bound ||C|| ||A^(j-1)|| ||B||, not against the trial's largest
    parameter: an unstable plant's parameters grow along the trial, so beside the last ones the first would
    look like zeros (1/(z - 1.2) at N = 200: d = 48 instead of 1). A^(j-1) is kept normalised, so no power
    overflows.
    """
    c_norm, b_norm = np.linalg.norm(plant.c, 2), np.linalg.norm(plant.b, 2)
    if np.linalg.norm(plant.d, 2) > _ZERO_MARKOV * c_norm * b_norm:
        return 0
    power = np.eye(plant.n)  # A^(j-1) / ||A^(j-1)||
    for j in range(1, n_samples):
        power_norm = np.linalg.norm(power, 2)
        if power_norm == 0.0:  # a nilpotent A: every later parameter is zero
            break
        markov = np.linalg.norm(plant.c @ power @ plant.b, 2)
        if markov > _ZERO_MARKOV * c_norm * power_norm * b_norm:
            return j
        power = plant.a @ power / power_norm
    raise DesignError("plant", "the plant's output does not depend on its input within a trial (G = 0)")


def classical_update(g: np.ndarray, q: np.ndarray) -> dict[str, float]:
    """u_{k+1} = u_k + Q e_k (7) gives e_{k+1} = (I - G Q) e_k (8).

    Converges iff rho(I - GQ) < 1 (9); converges monotonically in the 2-norm if ||I - GQ||_2 < 1.
    """
    t = np.eye(g.shape[0]) - g @ q
    rho = float(np.max(np.abs(np.linalg.eigvals(t))))
    norm = float(np.linalg.norm(t, 2))
    return {"spectral_radius": rho, "norm": norm, "converges": rho < 1.0, "monotonic": norm < 1.0}


def trial_to_trial(loop: ClosedLoop, n_samples: int) -> dict[str, float | bool]:
    """The ILC trial-to-trial map s_{k+1} = Phi s_k of the carried state (the internal models), and
    the error map it induces: e_k - e_inf = O_e (s_k - s_inf), so on the errors the carried state
    can produce, e_{k+1} - e_inf = O_e Phi O_e^+ (e_k - e_inf) (the analogue of (8)).

    rho(Phi) < 1 decides convergence; modes of Phi that the error cannot see (PBH: O_e v = 0, such
    as a mode at exactly 1 on the gantry) do not affect e, so `error_spectral_radius`, over the
    modes the error sees, decides convergence of e. ||O_e Phi O_e^+||_2 < 1 decides monotonic
    convergence of the error.
    """
    lmap = loop_map(loop, n_samples, ilc=True, noise=False)
    phi = lmap.phi
    obs_e = lmap.obs.reshape(n_samples, lmap.q, -1)[:, loop.m + loop.p :, :].reshape(n_samples * loop.m, -1)
    error_map = obs_e @ phi @ np.linalg.pinv(obs_e, rcond=1e-12)
    eigs, vecs = np.linalg.eig(phi)
    seen = np.linalg.norm(obs_e @ vecs, axis=0) > _UNOBSERVABLE * np.linalg.norm(obs_e, 2)
    rho = float(np.max(np.abs(eigs)))
    rho_seen = float(np.max(np.abs(eigs[seen]), initial=0.0))
    state_norm = float(np.linalg.norm(phi, 2))
    error_norm = float(np.linalg.norm(error_map, 2))
    return {
        "carried_states": int(phi.shape[0]),
        "spectral_radius": rho,
        "error_spectral_radius": rho_seen,
        "state_map_norm": state_norm,
        "error_map_norm": error_norm,
        "converges": rho_seen < 1.0,
        "monotonic": error_norm < 1.0,
    }
