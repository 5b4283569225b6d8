"""The closed loop of a plant and a designed controller, as one LTI system over z = [x; c].

Per sample, with exogenous w = [r; d] (reference, input disturbance) and measurement noise n:
  u = (I + Dc D)^-1 (Cc c + Dc (r - C x - D d - n)),   y = C x + D (u + d),   e = r - y - n,
  x+ = A x + B (u + d),   c+ = Ac c + Bc e.
Outputs are stacked as [y; u; e].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controller import Controller
from .plants import Plant

__all__ = ["ClosedLoop", "close_loop"]

_ROWS = 512


@dataclass(frozen=True)
class ClosedLoop:
    """z+ = a z + bw w + bn n, out = c z + dw w + dn n; `reset` marks the states ILC zeroes each trial,
    `delay_lines` where the controller's N-tap delay lines start in z."""

    a: np.ndarray
    bw: np.ndarray
    bn: np.ndarray
    c: np.ndarray
    dw: np.ndarray
    dn: np.ndarray
    reset: np.ndarray
    delay_lines: tuple[int, ...]
    m: int
    p: int

    @property
    def order(self) -> int:
        return self.a.shape[0]

    def split(self, out: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, u, e) from outputs stacked along the last axis."""
        m, p = self.m, self.p
        return out[..., :m], out[..., m : m + p], out[..., m + p :]


def close_loop(plant: Plant, controller: Controller) -> ClosedLoop:
    """Connect `plant` (the simulated, possibly perturbed, plant) and `controller`."""
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    n, m, p = plant.n, plant.m, plant.p
    nc = controller.a.shape[0]
    s = np.linalg.inv(np.eye(p) + controller.d @ d)
    sd = s @ controller.d
    # u = ku_z z + ku_w w + ku_n n
    ku_z = np.hstack([-sd @ c, s @ controller.c])
    ku_w = np.hstack([sd, -sd @ d])
    ku_n = -sd
    # y = cy z + dy_w w + dy_n n
    cy = np.hstack([c, np.zeros((m, nc))]) + d @ ku_z
    dy_w = d @ ku_w + np.hstack([np.zeros((m, m)), d])
    dy_n = d @ ku_n
    # e = r - y - n
    ce, de_w, de_n = -cy, np.hstack([np.eye(m), np.zeros((m, p))]) - dy_w, -np.eye(m) - dy_n
    # a = [[A, 0], [0, Ac]] + [B ku_z; Bc ce], written in place: at N = 2000 the controller is 4000 x 4000
    closed = np.empty((n + nc, n + nc))
    closed[:n] = np.hstack([a, np.zeros((n, nc))]) + b @ ku_z
    closed[n:, :n] = 0.0
    closed[n:, n:] = controller.a
    for rows in range(n, n + nc, _ROWS):  # the rank-m update a block of rows at a time: no n_z^2 temporary
        block = slice(rows, min(rows + _ROWS, n + nc))
        closed[block] += controller.b[block.start - n : block.stop - n] @ ce
    return ClosedLoop(
        a=closed,
        bw=np.vstack([b @ ku_w + np.hstack([np.zeros((n, m)), b]), controller.b @ de_w]),
        bn=np.vstack([b @ ku_n, controller.b @ de_n]),
        c=np.vstack([cy, ku_z, ce]),
        dw=np.vstack([dy_w, ku_w, de_w]),
        dn=np.vstack([dy_n, ku_n, de_n]),
        reset=np.r_[np.ones(n, bool), controller.reset],
        delay_lines=tuple(n + start for start in controller.delay_lines),
        m=m,
        p=p,
    )
