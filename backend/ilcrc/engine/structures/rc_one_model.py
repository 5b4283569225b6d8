"""Section 4.1, RC with one internal model: [K_r K] = -Ks on (41), a plant observer Lp, u = K_r x_r + K x_hat
(eqs. (39)-(40)); the explicit current-error loop, so error_path is "current" only; no reset."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..controller import Controller, Design
from ..freqresp import freqresp, plant_response, tap_sum
from ..loops import Loop, Ring
from ..scheme import Scheme
from ..stepped_form import RingForm
from .augmented import rc_augmented
from .base import Lqr, Structure, Weighting

if TYPE_CHECKING:
    from ..internal_model import InternalModel
    from ..plants import Plant

__all__ = ["RcOneModel"]


class RcOneModel(Structure):
    mode, models, section = "rc", 1, "4.1"
    title = "the explicit current-error loop"
    error_paths = ("current",)
    observer_weights = ("qo2", "ro")  # the plant observer weighs the plant states alone

    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        aa, ba, _, ar, br, _, _ = rc_augmented(plant, im)
        fb = self.state_feedback(lqr, aa, ba, weighting)
        est = self.estimator(lqr, plant.a, plant.c, weighting, "the plant observer")
        kr, kp = -fb.k[:, : im.order], -fb.k[:, im.order :]
        lp = est.k.T
        a, b, c, d = plant.a, plant.b, plant.c, plant.d
        bu = b - lp @ d
        controller = Controller(
            a=np.block([[ar, np.zeros((im.order, plant.n))], [bu @ kr, a - lp @ c + bu @ kp]]),
            b=np.vstack([br, -lp]),
            c=np.hstack([kr, kp]),
            d=np.zeros((plant.p, plant.m)),
            reset=np.zeros(im.order + plant.n, bool),
            delay_lines=im.lines(0),
        )
        return Design(
            scheme=scheme,
            plant=plant,
            n_samples=im.n_samples,
            controller=controller,
            internal_model=im,
            gains={"Kr": kr, "K": kp, "Lp": lp},
            feedback=aa - ba @ fb.k,
            estimator=a - lp @ c,
            lqr={"Ks": fb, "Lp": est},
            closed_loops=("Ks", "Lp"),
        )

    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        """u = K_r x_r + K x_hat reads every tap of the delay line, so H carries the FIR of those taps. Tap j
        holds its input delayed by N - j; tap 0 is the delay output.

        With x_hat = Xa u + Xe e and W = (I - K Xa + K Xe P)^-1: u = W (K_r0 out + J'(z) in),
        in = out + e, e = -P u, so H = (I + P W J')^-1 (I - P W K_r0).
        """
        n = des.n_samples
        plant = des.plant
        kr, kp, lp = des.gains["Kr"], des.gains["K"], des.gains["Lp"]
        a_o = plant.a - lp @ plant.c
        xa = freqresp(a_o, plant.b - lp @ plant.d, np.eye(plant.n), np.zeros((plant.n, plant.p)), zs)
        xe = freqresp(a_o, -lp, np.eye(plant.n), np.zeros((plant.n, plant.m)), zs)
        p_z = plant_response(plant, zs)
        eye_p = np.eye(plant.p)
        w = np.linalg.inv(eye_p - kp @ xa + kp @ xe @ p_z)
        taps = np.arange(1, n)
        j_prime = tap_sum(kr, n, zs, n - taps, taps)
        kr0 = kr.reshape(plant.p, plant.m, n)[:, :, 0]
        eye_m = np.eye(plant.m)
        pw = p_z @ w
        return np.linalg.solve(eye_m + pw @ j_prime, eye_m - pw @ kr0)

    def loop(self, des: Design) -> RcOneModelLoop:
        return RcOneModelLoop(des)


class RcOneModelLoop(Loop):
    """x = x_hat, ring Phi (x_r):
    u = K_r x_r + K x_hat;  x_r+ = A_r x_r + B_r e;  x_hat+ = A x_hat + B u - Lp (e + C x_hat + D u).
    """

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.phi = Ring(design.internal_model)
        self.rings = (self.phi,)
        self.gain_r = design.gains["Kr"]
        self.k_r, self.k_p, self.l_p = self.phi.rows(self.gain_r), design.gains["K"], design.gains["Lp"]

    def step(self, e: np.ndarray) -> np.ndarray:
        u = self.phi.read(self.k_r) + self.k_p @ self.x
        self.phi.shift(e)
        self.x = self.a @ self.x + self.b @ u - self.l_p @ (e + self.c @ self.x + self.d @ u)
        return u

    def mixing_form(self) -> tuple[tuple[RingForm, ...], np.ndarray]:
        """Columns [K_r x_r; x_hat; e; Phi's output], rows [u; Phi's tail e; x_hat+]:
        x_hat+ = (B - Lp D) u + (A - Lp C) x_hat - Lp e with u = K_r x_r + K x_hat."""
        p, m, n = self.k_p.shape[0], self.c.shape[0], self.x.size
        bu = self.b - self.l_p @ self.d
        u = np.hstack([np.eye(p), self.k_p, np.zeros((p, 2 * m))])
        tail = np.hstack([np.zeros((m, p + n)), np.eye(m), np.zeros((m, m))])
        x = np.hstack([bu, self.a - self.l_p @ self.c + bu @ self.k_p, -self.l_p, np.zeros((n, m))])
        phi = RingForm(name="phi", channels=m, read=self.gain_r.copy(), inject=np.zeros((self.order, 0)))
        return (phi,), np.vstack([u, tail, x])
