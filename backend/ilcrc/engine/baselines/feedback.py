"""The documented stabilising feedback controller of an axis: the inner loop of the plug-in RC (and of any
baseline that needs one; the lifted ILC families act on the plant of (4)-(5) alone, reset every trial).

Design rule (docs/design.md, section 7.3): an observer-based LQ regulator of the plant alone,

    K  = dlqr(A, B, C^T C, RHO_C I)          output weight 1, input weight RHO_C
    Lp = dlqr(A^T, C^T, B B^T, RHO_O I)^T     input-noise model B B^T, measurement weight RHO_O
    x_hat+ = A x_hat + B u - Lp (eps + C x_hat + D u),   u = -K x_hat,

where eps is the error the loop regulates (e, plus the RC signal w for the plug-in RC), as in the observer of
Section 4.1 without its internal model. The weights do not depend on the state coordinates (C^T C, B B^T), and
separation makes the loop Schur (eig(A - BK) and eig(A - Lp C)). On the gantry, RHO_C = RHO_O = 1e-6 give a
closed loop with |z| <= 0.895 and a complementary sensitivity of 0.71 at 5 Hz (its bandwidth).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DesignError
from ..plants import Plant
from ..riccati import RiccatiError, dlqr

__all__ = ["RHO_C", "RHO_O", "Feedback", "feedback"]

RHO_C = 1e-6
"""Input weight of the regulator (per unit of u^2, against 1 per unit of y^2)."""
RHO_O = 1e-6
"""Measurement weight of the observer (against the input-noise model B B^T)."""


@dataclass(frozen=True)
class Feedback:
    """The controller from eps to u: x_hat+ = a x_hat + b eps, u = c x_hat (no feedthrough)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    k: np.ndarray
    lp: np.ndarray


def feedback(plant: Plant) -> Feedback:
    """The stabilising controller of `plant` by the rule above; DesignError when the plant is not
    stabilisable and detectable."""
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    try:
        k = dlqr(a, b, c.T @ c, RHO_C * np.eye(plant.p)).k
        lp = dlqr(a.T, c.T, b @ b.T, RHO_O * np.eye(plant.m)).k.T
    except RiccatiError as exc:
        raise DesignError("plant", f"the stabilising feedback controller cannot be designed ({exc})") from None
    return Feedback(a=a - b @ k - lp @ c + lp @ d @ k, b=-lp, c=-k, k=k, lp=lp)
