"""Section 4.2, ILC with one internal model and output injection: [L_l; L'_l] on (49) by the dual LQR (54),
the innovation (I - D D_l)^-1 (e + C x_hat); x and x_hat reset between trials, x_l carries over."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..controller import Controller, Design
from ..errors import DesignError
from ..freqresp import freqresp, plant_response, tap_sum
from ..loops import Loop, Ring
from ..scheme import Scheme
from ..stepped_form import RingForm
from .augmented import ilc_augmented
from .base import Lqr, Structure, Weighting

if TYPE_CHECKING:
    from ..internal_model import InternalModel
    from ..plants import Plant

__all__ = ["IlcOneModel"]


class IlcOneModel(Structure):
    mode, models, section = "ilc", 1, "4.2"
    title = "ILC with one internal model (output injection)"
    observer_weights = ()  # no observer apart from the injection itself

    def input_weight_size(self, plant: Plant) -> int:
        """r weighs the outputs: the dual LQR's inputs are the m output channels."""
        return plant.m

    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        aa, _, ca, _, al, _, cl, dl = ilc_augmented(plant, im)
        inj = lqr(aa.T, ca.T, weighting["q"], weighting["r"], f"the output injection of Section {self.section}")
        g = inj.k.T
        ll, llp = g[: im.order], g[im.order :]
        a, b, c, d = plant.a, plant.b, plant.c, plant.d
        try:
            mi = np.linalg.inv(np.eye(plant.m) - d @ dl)
        except np.linalg.LinAlgError:
            raise DesignError("plant", "I - D D_l is singular: the innovation of Section 4.2 is undefined") from None
        bx = b @ dl - llp
        controller = Controller(
            a=np.block([[al, ll @ mi @ c], [np.zeros((plant.n, im.order)), a + bx @ mi @ c]]),
            b=np.vstack([ll @ mi, bx @ mi]),
            c=np.hstack([cl, dl @ mi @ c]),
            d=dl @ mi,
            reset=np.r_[np.zeros(im.order, bool), np.ones(plant.n, bool)],
            delay_lines=im.lines(0),
        )
        return Design(
            scheme=scheme,
            plant=plant,
            n_samples=im.n_samples,
            controller=controller,
            internal_model=im,
            gains={"L_l": ll, "L'_l": llp, "G": g},
            feedback=aa - g @ ca,
            estimator=a,
            lqr={"G": inj},
            closed_loops=("G", None),
        )

    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        """x_l+ = A_l x_l + L_l u~ injects into every tap, so H carries the FIR of those taps. The delay output
        obeys out = z^-N out + L'(z) u~ with L'(z) = sum_j L_l[j] z^-(j+1) (cf. (45)); with u~ = T out from
        the plant and x_hat, H = (I - L' T)^-1.
        """
        n = des.n_samples
        plant = des.plant
        ll, llp = des.gains["L_l"], des.gains["L'_l"]
        d_w = des.internal_model.d_w
        dl = d_w * np.eye(plant.p)  # ILC has p = m
        mi = np.linalg.inv(np.eye(plant.m) - plant.d @ dl)
        x = freqresp(plant.a, plant.b @ dl - llp, np.eye(plant.n), np.zeros((plant.n, plant.m)), zs)
        p_z = plant_response(plant, zs)
        lhs = np.eye(plant.m) + mi @ p_z @ dl - mi @ plant.c @ x
        t = -np.linalg.solve(lhs, mi @ p_z)
        taps = np.arange(n)
        l_prime = tap_sum(ll.T, n, zs, taps + 1, taps).transpose(0, 2, 1)  # (len(zs), p, m)
        eye_p = np.eye(plant.p)
        return np.linalg.inv(eye_p - l_prime @ t)

    def loop(self, des: Design) -> IlcOneModelLoop:
        return IlcOneModelLoop(des)


class IlcOneModelLoop(Loop):
    """x = x_hat, ring x_l: u~ = (I - D D_l)^-1 (e + C x_hat);  u = C_l x_l + D_l u~;
    x_l+ = A_l x_l + L_l u~;  x_hat+ = A x_hat + (B D_l - L'_l) u~.
    """

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi = Ring(design.internal_model)
        self.rings = (self.phi,)
        self.mi = np.linalg.inv(np.eye(self.d.shape[0]) - self.d_w * self.d)
        self.gain_l = design.gains["L_l"]
        self.l_l = self.phi.cols(self.gain_l)
        self.bx = self.d_w * self.b - design.gains["L'_l"]

    def step(self, e: np.ndarray) -> np.ndarray:
        ut = self.mi @ (e + self.c @ self.x)
        u = self.phi.output() + self.d_w * ut
        self.phi.shift()
        self.phi.inject(self.l_l, ut)
        self.x = self.a @ self.x + self.bx @ ut
        return u

    def mixing_form(self) -> tuple[tuple[RingForm, ...], np.ndarray]:
        """Columns [x_hat; e; Phi's output], rows [u; no tail; u~ injected through L_l; x_hat+], with
        u~ = (I - D D_l)^-1 (e + C x_hat)."""
        p, m, n = self.b.shape[1], self.c.shape[0], self.x.size
        ut = np.hstack([self.mi @ self.c, self.mi, np.zeros((m, p))])
        u = self.d_w * ut + np.hstack([np.zeros((p, n + m)), np.eye(p)])
        x = np.hstack([self.a, np.zeros((n, m + p))]) + self.bx @ ut
        phi = RingForm(name="phi", channels=p, read=np.zeros((0, self.order)), inject=self.gain_l.copy())
        return (phi,), np.vstack([u, np.zeros((p, n + m + p)), ut, x])
