"""The augmented systems that the two-model and one-model structures of a mode share: (25) for ILC (Sections
3.1, 4.2) and (34) for RC (Sections 3.2, 4.1)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..internal_model import InternalModel
    from ..plants import Plant

__all__ = ["ilc_augmented", "rc_augmented"]


def ilc_augmented(plant: Plant, im: InternalModel) -> tuple[np.ndarray, ...]:
    """(25): Aa = [[A_l, 0], [B C_l, A]], Ba = [B_l; B D_l], Ca = [D C_l, C], Da = D D_l; then A_l, B_l, C_l, D_l."""
    al, bl, cl, dl = im.matrices()
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    aa = np.block([[al, np.zeros((im.order, plant.n))], [b @ cl, a]])
    ba = np.vstack([bl, b @ dl])
    ca = np.hstack([d @ cl, c])
    return aa, ba, ca, d @ dl, al, bl, cl, dl


def rc_augmented(plant: Plant, im: InternalModel) -> tuple[np.ndarray, ...]:
    """(34): Aa = [[A_r, -B_r C], [0, A]], Ba = [-B_r D; B], Cv = [C_r, -D_r C]; then A_r, B_r, C_r, D_r."""
    ar, br, cr, dr = im.matrices()
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    aa = np.block([[ar, -br @ c], [np.zeros((plant.n, im.order)), a]])
    ba = np.vstack([-br @ d, b])
    cv = np.hstack([cr, -dr @ c])
    return aa, ba, cv, ar, br, cr, dr
