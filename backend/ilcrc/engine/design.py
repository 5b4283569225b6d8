"""LQR design of the four structures (Sections 3.1, 3.2, 4.1, 4.2), as DESIGN.md pins them.

Every design ends in one object: a linear controller from the error e to the plant input u,
  c(i+1) = Ac c(i) + Bc e(i),   u(i) = Cc c(i) + Dc e(i),
with a mask of the controller states that ILC resets between trials. The simulation and the
analysis need nothing else of the scheme.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.linalg import block_diag

from .errors import DesignError
from .internal_model import InternalModel
from .plants import Plant
from .riccati import LqrSolution, RiccatiError, dlqr
from .spec import ObserverWeights, Scheme, Weights

__all__ = ["Controller", "Design", "design", "check_inputs", "weight_sizes"]


@dataclass(frozen=True)
class Controller:
    """c+ = a c + b e, u = c c + d e; `reset` marks the states zeroed between ILC trials, `delay_lines`
    where the N-tap delay lines of the internal models (and their estimates) start in c."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    reset: np.ndarray
    delay_lines: tuple[int, ...]


@dataclass(frozen=True)
class Design:
    """A designed scheme: its controller, the gains by the paper's names, and the separated spectra.

    `feedback` is the matrix of the state-feedback (or output-injection) equivalent system
    (31)/(37)/(41)/(49), `estimator` that of the estimator error; their eigenvalues (computed on first
    use: the simulation does not need them) together are the spectrum of
    the closed loop (separation). In Section 4.2 the "estimator" part is eig(A): the plant itself
    runs open loop within a trial, only x - x_hat is injected. `internal_model` is the real Phi.
    """

    scheme: Scheme
    plant: Plant
    n_samples: int
    controller: Controller
    internal_model: InternalModel
    gains: dict[str, np.ndarray]
    feedback: np.ndarray = field(repr=False)
    estimator: np.ndarray = field(repr=False)
    lqr: dict[str, LqrSolution] = field(repr=False)
    closed_loops: tuple[str | None, str | None] = (None, None)
    """The LQR whose closed loop (A - BK, or its transpose for a dual) `feedback` and `estimator` are: their
    eigenvalues are then that solution's poles when its solver found them, instead of an O(n^3) eig."""

    @cached_property
    def feedback_eigs(self) -> np.ndarray:
        return self._eigs(self.feedback, self.closed_loops[0])

    @cached_property
    def estimator_eigs(self) -> np.ndarray:
        return self._eigs(self.estimator, self.closed_loops[1])

    def _eigs(self, matrix: np.ndarray, lqr: str | None) -> np.ndarray:
        poles = None if lqr is None else self.lqr[lqr].poles
        return np.linalg.eigvals(matrix) if poles is None else poles


def design(scheme: Scheme, plant: Plant, n_samples: int, weights: Weights, observer: ObserverWeights) -> Design:
    """Design `scheme` for `plant` with N = n_samples; raises DesignError when it cannot be done."""
    check_inputs(scheme, plant, n_samples, weights, observer)
    builder = {
        ("ilc", 2): _ilc_two_models,
        ("rc", 2): _rc_two_models,
        ("rc", 1): _rc_one_model,
        ("ilc", 1): _ilc_one_model,
    }[(scheme.mode, scheme.models)]
    return builder(scheme, plant, n_samples, _weighting(scheme, plant, n_samples, weights, observer))


def check_inputs(scheme: Scheme, plant: Plant, n_samples: int, weights: Weights, observer: ObserverWeights) -> None:
    """The design's checks that need no Riccati equation (microseconds): channel counts and weight list
    lengths; DesignError names the field ("plant", "weights.q1", ...)."""
    if plant.p < plant.m:
        raise DesignError("plant", f"needs p >= m inputs (eq. (9)), got p = {plant.p}, m = {plant.m}")
    if scheme.mode == "ilc" and plant.p != plant.m:
        raise DesignError(
            "plant", f"ILC places I_p (x) Phi in the input space and observes it through m outputs: with "
            f"p = {plant.p} > m = {plant.m} its modes are not detectable, so ILC needs p = m"
        )
    for name, size in weight_sizes(scheme, plant, n_samples).items():
        value = _weight(weights, observer, name)
        if isinstance(value, list) and len(value) != size:
            raise DesignError(name, f"has {len(value)} entries; this design needs 1 or {size}")


def weight_sizes(scheme: Scheme, plant: Plant, n_samples: int) -> dict[str, int]:
    """The entries each weight list must have (a scalar q stands for q I): q1 weighs the internal model
    (N states per channel), q2 the plant states, r the inputs of the LQR problem (the outputs, for the
    output injection of Section 4.2); observer weights exist where there is an estimator."""
    order = n_samples * (plant.p if scheme.mode == "ilc" else plant.m)
    injection = (scheme.mode, scheme.models) == ("ilc", 1)
    sizes = {"weights.q1": order, "weights.q2": plant.n, "weights.r": plant.m if injection else plant.p}
    if scheme.models == 2:
        sizes["observer.qo1"] = order
    if not injection:
        sizes |= {"observer.qo2": plant.n, "observer.ro": plant.m}
    return sizes


def _weight(weights: Weights, observer: ObserverWeights, name: str) -> float | list[float]:
    group, field_name = name.split(".")
    return getattr(weights if group == "weights" else observer, field_name)


def _weighting(scheme: Scheme, plant: Plant, n_samples: int, w: Weights, o: ObserverWeights) -> dict[str, np.ndarray]:
    """The LQR weight matrices: q = diag(Q1, Q2) and r (cost (32)); qo and ro of the estimator, where
    there is one (Section 4.1's plant observer weighs the plant states alone)."""
    d = {name: _diag(_weight(w, o, name), size) for name, size in weight_sizes(scheme, plant, n_samples).items()}
    out = {"q": block_diag(d["weights.q1"], d["weights.q2"]), "r": d["weights.r"]}
    if "observer.qo1" in d:
        out["qo"] = block_diag(d["observer.qo1"], d["observer.qo2"])
    elif "observer.qo2" in d:
        out["qo"] = d["observer.qo2"]
    if "observer.ro" in d:
        out["ro"] = d["observer.ro"]
    return out


def _diag(value: float | list[float], size: int) -> np.ndarray:
    """q I for a scalar, diag(q) for a list (its length checked by `check_inputs`)."""
    if isinstance(value, list):
        return np.diag(np.asarray(value, dtype=float))
    return value * np.eye(size)


def _lqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, what: str) -> LqrSolution:
    try:
        return dlqr(a, b, q, r)
    except RiccatiError as exc:
        raise DesignError(
            "scheme", f"{what} cannot be designed ({exc}); is the pair stabilisable/detectable? "
            "A plant zero or pole on z^N = 1 blocks the internal model."
        ) from None


def _ilc_augmented(plant: Plant, im: InternalModel) -> tuple[np.ndarray, ...]:
    """(25): Aa = [[A_l, 0], [B C_l, A]], Ba = [B_l; B D_l], Ca = [D C_l, C], Da = D D_l."""
    al, bl, cl, dl = im.matrices()
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    aa = np.block([[al, np.zeros((im.order, plant.n))], [b @ cl, a]])
    ba = np.vstack([bl, b @ dl])
    ca = np.hstack([d @ cl, c])
    return aa, ba, ca, d @ dl, al, bl, cl, dl


def _rc_augmented(plant: Plant, im: InternalModel) -> tuple[np.ndarray, ...]:
    """(34): Aa = [[A_r, -B_r C], [0, A]], Ba = [-B_r D; B], Cv = [C_r, -D_r C]."""
    ar, br, cr, dr = im.matrices()
    a, b, c, d = plant.a, plant.b, plant.c, plant.d
    aa = np.block([[ar, -br @ c], [np.zeros((plant.n, im.order)), a]])
    ba = np.vstack([-br @ d, b])
    cv = np.hstack([cr, -dr @ c])
    return aa, ba, cv, ar, br, cr, dr


def _ilc_two_models(scheme: Scheme, plant: Plant, n_samples: int, wt: dict[str, np.ndarray]) -> Design:
    """Section 3.1: state feedback K on (25), estimator Lo by the dual LQR; Phi in the input space."""
    im = InternalModel(n_samples, plant.p, scheme.error_path)
    aa, ba, ca, da, al, bl, cl, dl = _ilc_augmented(plant, im)
    fb = _lqr(aa, ba, wt["q"], wt["r"], "the state feedback of Section 3.1")
    est = _lqr(aa.T, ca.T, wt["qo"], wt["ro"], "the estimator of Section 3.1")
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
        scheme, plant, n_samples, controller, im, {"K": k, "Lo": lo, "F": f},
        aa - ba @ k, aa - lo @ ca, {"K": fb, "Lo": est}, ("K", "Lo"),
    )


def _rc_two_models(scheme: Scheme, plant: Plant, n_samples: int, wt: dict[str, np.ndarray]) -> Design:
    """Section 3.2: state feedback K on (34), estimator Lo of (36) by the dual LQR; Phi in the output space."""
    im = InternalModel(n_samples, plant.m, scheme.error_path)
    aa, ba, cv, ar, br, cr, dr = _rc_augmented(plant, im)
    fb = _lqr(aa, ba, wt["q"], wt["r"], "the state feedback of Section 3.2")
    est = _lqr(aa.T, cv.T, wt["qo"], wt["ro"], "the estimator of Section 3.2")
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
        scheme, plant, n_samples, controller, im, {"K": k, "Lo": lo, "F": f},
        aa - ba @ k, aa - lo @ cv, {"K": fb, "Lo": est}, ("K", "Lo"),
    )


def _rc_one_model(scheme: Scheme, plant: Plant, n_samples: int, wt: dict[str, np.ndarray]) -> Design:
    """Section 4.1: [K_r K] = -Ks on (41), plant observer Lp; u = K_r x_r + K x_hat, eqs. (39)-(40)."""
    im = InternalModel(n_samples, plant.m, "current")
    aa, ba, _, ar, br, _, _ = _rc_augmented(plant, im)
    fb = _lqr(aa, ba, wt["q"], wt["r"], "the state feedback of Section 4.1")
    est = _lqr(plant.a.T, plant.c.T, wt["qo"], wt["ro"], "the plant observer of Section 4.1")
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
        scheme, plant, n_samples, controller, im, {"Kr": kr, "K": kp, "Lp": lp},
        aa - ba @ fb.k, a - lp @ c, {"Ks": fb, "Lp": est}, ("Ks", "Lp"),
    )


def _ilc_one_model(scheme: Scheme, plant: Plant, n_samples: int, wt: dict[str, np.ndarray]) -> Design:
    """Section 4.2: output injection [L_l; L'_l] on (49) by the dual LQR (54); innovation (I - D D_l)^-1 (e + C x_hat)."""
    im = InternalModel(n_samples, plant.p, scheme.error_path)
    aa, _, ca, _, al, _, cl, dl = _ilc_augmented(plant, im)
    inj = _lqr(aa.T, ca.T, wt["q"], wt["r"], "the output injection of Section 4.2")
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
        scheme, plant, n_samples, controller, im, {"L_l": ll, "L'_l": llp, "G": g},
        aa - g @ ca, a, {"G": inj}, ("G", None),
    )
