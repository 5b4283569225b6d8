"""The closed loop of a plant and a designed controller, as one LTI system over z = [x; c].

Per sample, with exogenous w = [r; d] (reference, input disturbance) and measurement noise n:
  u = (I + Dc D)^-1 (Cc c + Dc (r - C x - D d - n)),   y = C x + D (u + d),   e = r - y - n,
  x+ = A x + B (u + d),   c+ = Ac c + Bc e.
Outputs are stacked as [y; u; e].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .controller import Controller
from .plants import Plant

__all__ = ["ClosedLoop", "close_loop"]

_ROWS = 512


@dataclass(frozen=True)
class ClosedLoop:
    """z+ = a z + bw w + bn n, out = c z + dw w + dn n; `reset` marks the states ILC zeroes each trial,
    `delay_lines` where the controller's N-tap delay lines start in z.

    a = [upper; [0, Ac] + Bc ce] (the plant's rows, then the controller's) is assembled on first use:
    `block` reads parts of it without (at N = 2000 it is 4014 x 4014, and the delay-line simulation needs
    only its small blocks and products with the line-to-line block)."""

    upper: np.ndarray  # (n, n + nc)
    ac: np.ndarray  # (nc, nc)
    bc: np.ndarray  # (nc, m)
    ce: np.ndarray  # (m, n + nc)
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
        return self.upper.shape[1]

    @cached_property
    def a(self) -> np.ndarray:
        n, nc = self.upper.shape[0], self.ac.shape[0]
        closed = np.empty((n + nc, n + nc))
        closed[:n] = self.upper
        closed[n:, :n] = 0.0
        closed[n:, n:] = self.ac
        for rows in range(n, n + nc, _ROWS):  # the rank-m update a block of rows at a time: no n_z^2 temporary
            block = slice(rows, min(rows + _ROWS, n + nc))
            closed[block] += self.bc[block.start - n : block.stop - n] @ self.ce
        return closed

    def block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """a[rows][:, cols] without assembling a."""
        n = self.upper.shape[0]
        out = np.zeros((rows.size, cols.size))
        plant_rows, own = rows < n, cols >= n
        out[plant_rows] = self.upper[np.ix_(rows[plant_rows], cols)]
        lower = rows[~plant_rows] - n
        part = self.bc[lower] @ self.ce[:, cols]
        part[:, own] += self.ac[np.ix_(lower, cols[own] - n)]
        out[~plant_rows] = part
        return out

    def lines_times(self, lines: slice, x: np.ndarray) -> np.ndarray:
        """a[lines, lines] @ x for controller states `lines` (a slice of z past the plant's)."""
        n = self.upper.shape[0]
        own = slice(lines.start - n, lines.stop - n)
        return self.ac[own, own] @ x + self.bc[own] @ (self.ce[:, lines] @ x)

    def lines_left(self, lines: slice, y: np.ndarray) -> np.ndarray:
        """y @ a[lines, lines]."""
        n = self.upper.shape[0]
        own = slice(lines.start - n, lines.stop - n)
        return y @ self.ac[own, own] + (y @ self.bc[own]) @ self.ce[:, lines]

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
    return ClosedLoop(
        upper=np.hstack([a, np.zeros((n, nc))]) + b @ ku_z,
        ac=controller.a,
        bc=controller.b,
        ce=ce,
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
