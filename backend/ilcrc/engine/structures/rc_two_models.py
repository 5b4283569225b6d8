"""Section 3.2, RC with two internal models: state feedback K on (34), the estimator Lo of (36) by the dual
LQR, Phi in the output space; no reset (trial k is period k of one continuous run)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..controller import Controller, Design
from ..freqresp import closed_loop_freqresp, loop_h, plant_response
from ..loops import TwoModelsLoop
from ..scheme import Scheme
from .augmented import rc_augmented
from .base import Lqr, Structure, Weighting

if TYPE_CHECKING:
    from ..internal_model import InternalModel
    from ..plants import Plant

__all__ = ["RcTwoModels"]


class RcTwoModels(Structure):
    mode, models, section = "rc", 2, "3.2"
    title = "RC with two internal models"

    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        aa, ba, cv, ar, br, cr, dr = rc_augmented(plant, im)
        fb = self.state_feedback(lqr, aa, ba, weighting)
        est = self.estimator(lqr, aa, cv, weighting)
        k, lo = fb.k, est.k.T
        f = aa - ba @ k - lo @ (cv + dr @ plant.d @ k)
        nx = im.order + plant.n
        controller = Controller(
            a=np.block([[ar, np.zeros((im.order, nx))], [lo @ cr, f]]),
            b=np.vstack([br, lo @ dr]),
            c=np.hstack([np.zeros((plant.p, im.order)), -k]),
            d=np.zeros((plant.p, plant.m)),
            reset=np.zeros(im.order + nx, bool),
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
            estimator=aa - lo @ cv,
            lqr={"K": fb, "Lo": est},
            closed_loops=("K", "Lo"),
        )

    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        """R(z) = -K (zI - F)^-1 Lo (36) maps v to u; T = P R; (19) and its current-error form."""
        k, lo = des.gains["K"], des.gains["Lo"]
        aa, ba, cv, _, _, _, dr = rc_augmented(des.plant, des.internal_model)
        # F = Aa - (Ba + Lo D_r D) K - Lo Cv: the delay line of Aa and a rank-(p + m) update
        r_z = closed_loop_freqresp(aa, np.hstack([ba + lo @ dr @ des.plant.d, lo]), np.vstack([k, cv]), lo, -k, zs)
        return loop_h(plant_response(des.plant, zs) @ r_z, des.internal_model.d_w)

    def loop(self, des: Design) -> RcTwoModelsLoop:
        return RcTwoModelsLoop(des)


class RcTwoModelsLoop(TwoModelsLoop):
    """Phi = x_r:  v = C_r x_r + D_r e;  x_r+ = A_r x_r + B_r e;  u = -K xi;
    xi+ = Aa xi + Ba u + Lo s,  s = v - Cv xi + D_r D u = v - C_r xi_m + D_r y^,  y^ = C xi_p + D u
    (Aa xi + Ba u: xi_m shifts in -y^, xi_p+ = A xi_p + B u).
    """

    lo_sign = 1.0

    def mixing(self) -> np.ndarray:
        """Rows [u; y^; s; x+] on w = [eta = K_m xi_m; x; e; phi; est]: u = eta + K_p x, y^ = C x + D u,
        s = phi + D_w e - est + D_w y^, x+ = A x + B u + Lo_p s."""
        p, m, n = self.k_p.shape[0], self.c.shape[0], self.x.size
        eye_p, eye_m = np.eye(p), np.eye(m)
        u = np.hstack([eye_p, self.k_p, np.zeros((p, m)), np.zeros((p, m)), np.zeros((p, m))])
        yhat = self.d @ u + np.hstack([np.zeros((m, p)), self.c, np.zeros((m, 3 * m))])
        s = self.d_w * yhat + np.hstack([np.zeros((m, p + n)), self.d_w * eye_m, eye_m, -eye_m])
        x = np.hstack([np.zeros((n, p)), self.a, np.zeros((n, 3 * m))]) + self.b @ u + self.lo_p @ s
        return np.vstack([u, yhat, s, x])

    def stepped_rows(self) -> tuple[np.ndarray, ...]:
        """u; Phi shifts in e, the copy -y^ and gets Lo_m s; x+."""
        p, m, n = self.k_p.shape[0], self.c.shape[0], self.x.size
        e = np.hstack([np.zeros((m, p + n)), np.eye(m), np.zeros((m, 2 * m))])
        return self.mix[:p], e, -self.mix[p : p + m], self.mix[p + m : p + 2 * m], self.mix[p + 2 * m :]

    def step(self, e: np.ndarray) -> np.ndarray:
        p, m = self.k_p.shape[0], self.c.shape[0]
        out = self.combine(e)
        u, yhat, s = out[:p], out[p : p + m], out[p + m : p + 2 * m]
        self.phi.shift(e)
        self.est.shift(-yhat)
        self.est.inject(self.lo_m, s)
        self.x = out[p + 2 * m :]
        return u
