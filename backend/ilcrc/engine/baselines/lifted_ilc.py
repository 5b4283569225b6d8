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
from ..lifted import lifted_plant
from ..plants import Plant

__all__ = ["LiftedPlant", "lift", "relative_degree", "trials"]

_ZERO_MARKOV = 1e-12
"""A Markov parameter C A^(j-1) B is zero when its norm is below this fraction of ||C|| ||A^(j-1)|| ||B||, the
size its rounding scales with (D: of ||C|| ||B||)."""
_GROWTH = 1e8
"""Largest growth of the Markov parameters within a trial, max_j ||C A^(j-1) B|| / max(||C|| ||B||, ||D||), that
the lifted families accept: y = G u then carries rounding of about 1e-16 x this relative to the first parameters,
half the digits of double precision (an unstable plant reaches it: 1/(z - 1.1) at N = 200 grows by 1.6e8)."""
_DIVERGED = 1e150
"""As `simulate.check_bounded`: a run whose inputs pass this has diverged."""
_TINY = np.finfo(float).tiny


@dataclass(frozen=True)
class LiftedPlant:
    """G (N m, N p), its learnable block G_r and the relative degree d of a plant over N samples."""

    g: np.ndarray
    g_r: np.ndarray
    degree: int
    m: int
    p: int
    n_samples: int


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


def lift(plant: Plant, n_samples: int) -> LiftedPlant:
    """The lifted plant of (5) over N samples; DesignError when its Markov parameters grow beyond _GROWTH within
    the trial (an unstable plant), where the lifted trials and their condition would be rounding."""
    g = lifted_plant(plant, n_samples)
    m, p = plant.m, plant.p
    with np.errstate(over="ignore", invalid="ignore"):
        scale = max(np.linalg.norm(plant.c, 2) * np.linalg.norm(plant.b, 2), np.linalg.norm(plant.d, 2), _TINY)
        growth = np.max(np.abs(g[:, :p])) / scale
    if not growth <= _GROWTH:  # also inf or nan: G overflowed
        poles = np.max(np.abs(np.linalg.eigvals(plant.a)))
        raise DesignError(
            "plant",
            f"its Markov parameters grow to {growth:.1e} x max(||C|| ||B||, ||D||) within a trial of "
            f"N = {n_samples} samples (largest pole |z| = {poles:.4g}): the lifted trials y = G u would keep fewer "
            f"than half the digits of double precision (the limit is {_GROWTH:.0e}); a shorter trial can, or a paper "
            "variant, whose loop stabilises the plant",
        )
    d = relative_degree(plant, n_samples)
    return LiftedPlant(g=g, g_r=g[d * m :, : (n_samples - d) * p], degree=d, m=m, p=p, n_samples=n_samples)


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
