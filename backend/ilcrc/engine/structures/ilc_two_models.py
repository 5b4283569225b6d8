"""Section 3.1, ILC with two internal models: state feedback K on (25), the estimator Lo by the dual LQR,
Phi in the input space; the plant and the plant part of the estimator reset between trials."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..controller import Controller, Design
from ..freqresp import closed_loop_freqresp, loop_h, plant_response
from ..loops import TwoModelsLoop
from ..scheme import Scheme
from .augmented import ilc_augmented
from .base import Lqr, Structure, Weighting

if TYPE_CHECKING:
    from ..internal_model import InternalModel
    from ..plants import Plant

__all__ = ["IlcTwoModels"]


class IlcTwoModels(Structure):
    mode, models, section = "ilc", 2, "3.1"
    title = "ILC with two internal models"

    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        aa, ba, ca, da, al, bl, cl, dl = ilc_augmented(plant, im)
        fb = self.state_feedback(lqr, aa, ba, weighting)
        est = self.estimator(lqr, aa, ca, weighting)
        k, lo = fb.k, est.k.T
        f = aa - ba @ k - lo @ (ca - da @ k)
        nx = im.order + plant.n
        controller = Controller(
            a=np.block([[al, -bl @ k], [np.zeros((nx, im.order)), f]]),
            b=np.vstack([np.zeros((im.order, plant.m)), -lo]),
            c=np.hstack([cl, -dl @ k]),
            d=np.zeros((plant.p, plant.m)),
            reset=np.r_[np.zeros(im.order + im.order, bool), np.ones(plant.n, bool)],
            delay_lines=im.lines(0) + im.lines(im.order),
        )
        return Design(
            scheme=scheme,
            plant=plant,
            n_samples=im.n_samples,
            controller=controller,
            internal_model=im,
            gains={"K": k, "Lo": lo, "F": f},
            feedback=aa - ba @ k,
            estimator=aa - lo @ ca,
            lqr={"K": fb, "Lo": est},
            closed_loops=("K", "Lo"),
        )

    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        """L(z) = K (zI - F)^-1 Lo (27) maps e to u~; T = L P; (28) for D_w = 0, (30) for D_w = 1."""
        k, lo = des.gains["K"], des.gains["Lo"]
        aa, ba, ca, da, *_ = ilc_augmented(des.plant, des.internal_model)
        # F = Aa - (Ba - Lo Da) K - Lo Ca: the delay line of Aa and a rank-(p + m) update
        l_z = closed_loop_freqresp(aa, np.hstack([ba - lo @ da, lo]), np.vstack([k, ca]), lo, k, zs)
        return loop_h(l_z @ plant_response(des.plant, zs), des.internal_model.d_w)

    def loop(self, des: Design) -> IlcTwoModelsLoop:
        return IlcTwoModelsLoop(des)


class IlcTwoModelsLoop(TwoModelsLoop):
    """Phi = w:  u~ = -K xi;  u = C_l w + D_l u~;  w+ = A_l w + B_l u~;
    xi+ = Aa xi + Ba u~ - Lo s,  s = Ca xi + Da u~ + e = D u^ + C xi_p + e,  u^ = C_l xi_m + D_l u~
    (Aa xi + Ba u~: xi_m shifts in u~, xi_p+ = A xi_p + B u^).
    """

    lo_sign = -1.0

    def mixing(self) -> np.ndarray:
        """Rows [u~; u; s; x+] on w = [eta = K_m xi_m; x; e; phi; est]: u~ = eta + K_p x, u = phi + D_w u~,
        u^ = est + D_w u~, s = D u^ + C x + e, x+ = A x + B u^ + Lo_p s."""
        p, m, n = self.k_p.shape[0], self.c.shape[0], self.x.size
        zp, zm = np.zeros((p, p)), np.zeros((p, m))
        ut = np.hstack([np.eye(p), self.k_p, zm, zp, zp])
        u = self.d_w * ut + np.hstack([zp, np.zeros((p, n)), zm, np.eye(p), zp])
        uhat = self.d_w * ut + np.hstack([zp, np.zeros((p, n)), zm, zp, np.eye(p)])
        s = self.d @ uhat + np.hstack([np.zeros((m, p)), self.c, np.eye(m), np.zeros((m, 2 * p))])
        x = np.hstack([np.zeros((n, p)), self.a, np.zeros((n, m + 2 * p))]) + self.b @ uhat + self.lo_p @ s
        return np.vstack([ut, u, s, x])

    def stepped_rows(self) -> tuple[np.ndarray, ...]:
        """u; both rings shift in u~; the copy gets Lo_m s; x+."""
        p, m = self.k_p.shape[0], self.c.shape[0]
        ut = self.mix[:p]
        return self.mix[p : 2 * p], ut, ut, self.mix[2 * p : 2 * p + m], self.mix[2 * p + m :]

    def step(self, e: np.ndarray) -> np.ndarray:
        p, m = self.k_p.shape[0], self.c.shape[0]
        out = self.combine(e)
        ut, u, s = out[:p], out[p : 2 * p], out[2 * p : 2 * p + m]
        self.phi.shift(ut)
        self.est.shift(ut)
        self.est.inject(self.lo_m, s)
        self.x = out[2 * p + m :]
        return u
