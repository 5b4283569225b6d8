"""Lifted ILC on the plant of (4)-(5): the plant reset to x = 0 before every trial, u_1 = 0, and

    y_k = G (u_k + d),   e_k = r - y_k - noise_k,   u_{k+1} = Q (u_k + L e_k),

with G the (N m, N p) lower block-triangular Toeplitz matrix of D, CB, CAB, ... (`lifted.lifted_plant`).

The first d samples of e (d the relative degree: the index of the first nonzero Markov parameter) do not
depend on u, and the last d samples of u reach no output of the trial. The learning therefore acts on the
square block G_r = G[d m:, :(N - d) p] (input samples 0..N-d-1 to output samples d..N-1), invertible when the
first nonzero Markov parameter is; u's last d samples stay 0. Each trial is two matrix-vector products.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DesignError, SimulationError
from ..lifted import lifted_plant, relative_degree
from ..plants import Plant

__all__ = ["LiftedPlant", "lift", "trials"]

_GROWTH = 1e8
"""Largest growth of the plant's state within a trial, max_j ||A^j||_F / ||I||_F, that the lifted families accept:
y = G u (and G's own Markov parameters C A^j B) then carry rounding of about 1e-16 x this, half the digits of double
precision. An unstable plant reaches it (1/(z - 1.1) at N = 200: 1.6e8), also one whose unstable mode is cancelled
by a zero and so hidden from G in exact arithmetic but not from its rounding."""
_DIVERGED = 1e150
"""As `simulate.check_bounded`: a run whose inputs pass this has diverged."""


@dataclass(frozen=True)
class LiftedPlant:
    """G (N m, N p), its learnable block G_r and the relative degree d of a plant over N samples."""

    g: np.ndarray
    g_r: np.ndarray
    degree: int
    m: int
    p: int
    n_samples: int


def lift(plant: Plant, n_samples: int) -> LiftedPlant:
    """The lifted plant of (5) over N samples; DesignError when its state grows beyond _GROWTH within the trial
    (an unstable plant), where the lifted trials and their condition would be rounding."""
    growth = _state_growth(plant, n_samples)
    if growth > _GROWTH:
        poles = np.max(np.abs(np.linalg.eigvals(plant.a)))
        raise DesignError(
            "plant",
            f"its state grows by {growth:.1e} within a trial of N = {n_samples} samples (largest pole |z| = "
            f"{poles:.4g}): the lifted trials y = G u would keep fewer than half the digits of double precision (the "
            f"limit is {_GROWTH:.0e}); a shorter trial can, or a paper variant, whose loop stabilises the plant",
        )
    g = lifted_plant(plant, n_samples)
    m, p = plant.m, plant.p
    d = relative_degree(plant, n_samples)
    return LiftedPlant(g=g, g_r=g[d * m :, : (n_samples - d) * p], degree=d, m=m, p=p, n_samples=n_samples)


def _state_growth(plant: Plant, n_samples: int) -> float:
    """max over j < N of ||A^j||_F / ||I||_F (inf beyond the range of floats), from the powers kept normalised."""
    if plant.n == 0:
        return 1.0
    power, unit, log_scale, log_growth = np.eye(plant.n), np.sqrt(plant.n), 0.0, 0.0
    for _ in range(1, n_samples):
        power = plant.a @ power
        size = float(np.linalg.norm(power))
        if size == 0.0:  # a nilpotent A
            break
        log_scale += np.log(size)
        log_growth = max(log_growth, log_scale - np.log(unit))
        power /= size
    with np.errstate(over="ignore"):
        return float(np.exp(log_growth))


def trials(
    true: np.ndarray,
    model: LiftedPlant,
    learn: np.ndarray,
    q: np.ndarray | None,
    r: np.ndarray,
    d: np.ndarray,
    noise: np.ndarray | None,
    count: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`count` trials of u_{k+1,r} = Q (u_{k,r} + L e_{k,r}) on the simulated plant's G (`true`, (N m, N p)):
    r (N, m), d (N p) input disturbance, noise (count, N, m) or None. Returns y, u, e: (count, N, m|p|m)."""
    n, m, p, deg = model.n_samples, model.m, model.p, model.degree
    free = true @ d.reshape(-1)  # the response to the disturbance, the same every trial
    u = np.zeros(n * p)
    ys, us, es = np.empty((count, n * m)), np.empty((count, n * p)), np.empty((count, n * m))
    for k in range(count):
        y = true @ u + free
        e = r.reshape(-1) - y - (0.0 if noise is None else noise[k].reshape(-1))
        ys[k], us[k], es[k] = y, u, e
        step = u[: (n - deg) * p] + learn @ e[deg * m :]
        u[: (n - deg) * p] = step if q is None else q @ step
        if not max(np.abs(u).max(), np.abs(e).max()) < _DIVERGED:  # also catches NaN
            raise SimulationError("", f"trial {k + 1}: the learning diverged (inputs or errors beyond {_DIVERGED:.0e})")
    return ys.reshape(count, n, m), us.reshape(count, n, p), es.reshape(count, n, m)
