"""The learning matrices L of the lifted ILC families (on the learnable block G_r of `lifted_ilc`) and their
convergence condition.

    p-type        L = gamma I                       u_{k+1}(i) = u_k(i) + gamma e_k(i + d)
    phase-lead    L = gamma S^lead                  u_{k+1}(i) = u_k(i) + gamma e_k(i + d + lead)
    gradient      L = beta G^T
    norm-optimal  L = (q G^T G + r I)^-1 q G^T      minimises q ||e_{k+1}||^2 + r ||u_{k+1} - u_k||^2
    inverse       L = beta (G^T G + delta I)^-1 G^T  beta G_r^-1 when delta = 0 (G_r is square and invertible when
                                                    the first nonzero Markov parameter is); Tikhonov with delta > 0

Without a Q-filter e_{k+1} = (I - G L) e_k, the error recursion (8): the iteration converges iff
rho(I - G L) < 1 (9) and converges monotonically in the 2-norm when ||I - G L||_2 < 1. With a Q-filter the
iterated map is u_{k+1} = Q (I - L G) u_k + Q L r, and its rho and norm decide.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy import linalg

from ..errors import DesignError
from ..plants import Plant
from .family import Builder, LiftedLaw
from .learning import Gradient, Inverse, NormOptimal, PhaseLead, PType
from .lifted_ilc import LiftedPlant, lift
from .qfilter import fir, lifted_q

__all__ = ["condition", "gradient", "inverse", "lifted_law", "norm_optimal", "p_type", "phase_lead"]

_SINGULAR = 1e12
"""G_r with a condition number beyond this is treated as singular by the inverse family."""

Matrix = Callable[[Any, LiftedPlant], np.ndarray]
"""matrix(params, lifted): a family's L ((N - d) p, (N - d) m) on the design model's G_r."""


def p_type(params: PType, lifted: LiftedPlant) -> np.ndarray:
    """L = gamma I."""
    return params.gamma * np.eye(lifted.g_r.shape[0])


def phase_lead(params: PhaseLead, lifted: LiftedPlant) -> np.ndarray:
    """L = gamma S^lead: the error read `lead` samples ahead."""
    return params.gamma * np.eye(lifted.g_r.shape[0], k=params.lead * lifted.m)


def gradient(params: Gradient, lifted: LiftedPlant) -> np.ndarray:
    """L = beta G^T."""
    return params.beta * lifted.g_r.T


def norm_optimal(params: NormOptimal, lifted: LiftedPlant) -> np.ndarray:
    """L = (q G^T G + r I)^-1 q G^T (`_damped_inverse`)."""
    return _damped_inverse(lifted.g_r, params.q, params.r)


def inverse(params: Inverse, lifted: LiftedPlant) -> np.ndarray:
    """L = beta (G^T G + delta I)^-1 G^T, or beta G_r^-1 when delta = 0 (DesignError if G_r is singular)."""
    g = lifted.g_r
    size = g.shape[0]
    if params.regularisation > 0:
        return params.beta * _damped_inverse(g, 1.0, params.regularisation)
    if np.linalg.cond(g) > _SINGULAR:
        raise DesignError(
            "learning.regularisation",
            f"G_r is singular (condition number {np.linalg.cond(g):.1e}): give a regularisation > 0",
        )
    return params.beta * linalg.solve(g, np.eye(size))


def _damped_inverse(g: np.ndarray, q: float, r: float) -> np.ndarray:
    """(q G^T G + r I)^-1 q G^T by a Cholesky solve, unless scipy finds q G^T G + r I singular or ill-conditioned
    (its reciprocal condition below machine precision: forming G^T G has lost r to rounding, as on an unstable
    plant, whose G spans many orders of magnitude); then from G = U S V^T as V diag(q s / (q s^2 + r)) U^T, the
    same matrix without squaring G."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", linalg.LinAlgWarning)
        try:
            return np.asarray(linalg.solve(q * g.T @ g + r * np.eye(g.shape[1]), q * g.T, assume_a="pos"))
        except (np.linalg.LinAlgError, linalg.LinAlgWarning):
            pass
    u, s, vt = np.linalg.svd(g)
    return np.asarray((vt.T * (q * s / (q * s**2 + r))) @ u.T)


def lifted_law(matrix: Matrix) -> Builder:
    """The builder of a lifted ILC family whose L is `matrix(params, lifted)`: G lifted over N samples (`lift`),
    L, the zero-phase Q-filter where the parameters have a cut-off (`q_cutoff_hz`), and the condition."""

    def build(plant: Plant, n_samples: int, params: Any) -> LiftedLaw:
        lifted = lift(plant, n_samples)
        learn = matrix(params, lifted)
        cutoff = getattr(params, "q_cutoff_hz", None)
        q = None if cutoff is None else lifted_q(fir(cutoff, plant.dt), n_samples - lifted.degree, plant.p)
        return LiftedLaw(lifted=lifted, learn=learn, q=q, condition=condition(lifted, learn, q))

    return build


def condition(lifted: LiftedPlant, learn: np.ndarray, q: np.ndarray | None) -> dict[str, Any]:
    """rho and 2-norm of the error map I - G L (8), and of Q (I - L G) when there is a Q-filter; whether the
    iteration converges (rho < 1, (9)) and converges monotonically (norm < 1) by the map that is iterated."""
    g = lifted.g_r
    rho, norm = _radius_and_norm(np.eye(g.shape[0]) - g @ learn)
    out: dict[str, Any] = {"map": "I - GL", "spectral_radius": rho, "norm": norm, "relative_degree": lifted.degree}
    if q is not None:
        q_rho, q_norm = _radius_and_norm(q @ (np.eye(g.shape[1]) - learn @ g))
        out |= {"map": "Q(I - LG)", "q_spectral_radius": q_rho, "q_norm": q_norm}
    rho, norm = (out["q_spectral_radius"], out["q_norm"]) if q is not None else (out["spectral_radius"], out["norm"])
    return out | {"converges": bool(rho < 1.0), "monotonic": bool(norm < 1.0)}


def _radius_and_norm(matrix: np.ndarray) -> tuple[float, float]:
    """rho and the 2-norm, by the cheapest exact route: a symmetric map (gradient, norm-optimal, inverse) by
    eigvalsh (its norm is its rho), a triangular one (p-type) by its diagonal, any other by eigvals and the SVD; a
    map beyond the range of finite numbers (a plant growing fast within the trial) has both infinite."""
    if not np.all(np.isfinite(matrix)):
        return np.inf, np.inf
    if np.array_equal(matrix, matrix.T) or np.allclose(matrix, matrix.T, rtol=0, atol=1e-14 * np.abs(matrix).max()):
        rho = float(np.max(np.abs(np.linalg.eigvalsh(matrix))))
        return rho, rho
    norm = float(np.linalg.norm(matrix, 2))
    if not np.any(np.triu(matrix, 1)):
        return float(np.max(np.abs(np.diag(matrix)))), norm
    return float(np.max(np.abs(np.linalg.eigvals(matrix)))), norm
