"""Analysis of a design: closed-loop spectrum and slowest modes, the equivalent system H(z) with the
sufficient condition (18), and, for ILC, the lifted trial-to-trial map.

H(z) is the transfer from the output of the delay chain z^-N inside the real internal model Phi to
its input, the rest of the loop closed (r = 0), so that the loop is the feedback connection of
z^-N I and H (Section 2, after Hara et al. [3]). With T the loop from Phi's output back to Phi's
input and D_w of (24), H = I - (I + D_w T)^-1 T; this is (28) (D_w = 0) and (30) (D_w = 1) for
Section 3.1 with T = L P, and (19) and its current-error form for Section 3.2 with T = P R.
Section 4.1 reads every tap of the delay line (u = K_r x_r + K x_hat) and Section 4.2 injects into
every tap (x_l+ = A_l x_l + L_l u~), so their H carries the FIR of those taps; see `_h_rc_one`
and `_h_ilc_one`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .closed_loop import close_loop
from .design import Design
from .freqresp import freqresp
from .lifted import trial_to_trial
from .run import design_axes
from .spec import RunSpec
from .threads import one_blas_thread

__all__ = ["analyse", "equivalent_h", "slowest_modes", "H_POINTS", "LIFTED_STATES"]

H_POINTS = 512
"""Frequencies on the unit circle at which ||H|| is evaluated (midpoints, so z = 1 is avoided)."""
LIFTED_STATES = 1600
"""Largest carried state (N p per internal model) whose lifted trial map is analysed: its eigen- and
singular-value decompositions are O(n^3), about 15 s at 1600 states here and minutes beyond."""


@one_blas_thread
def analyse(spec: RunSpec | dict[str, Any]) -> dict[str, Any]:
    """Per axis: eigenvalues, slowest modes, ||H||_inf < 1 check, and for ILC the lifted map."""
    report: dict[str, Any] = {}
    done: dict[int, dict[str, Any]] = {}
    for problem, des in design_axes(spec):
        if id(des) not in done:
            done[id(des)] = _analyse_design(des)
        report[problem.name] = done[id(des)]
    return {"axes": report}


def _analyse_design(des: Design) -> dict[str, Any]:
    dt = des.plant.dt
    loop = close_loop(des.plant, des.controller)
    eigs = np.concatenate([des.feedback_eigs, des.estimator_eigs])  # the closed loop's, by separation
    omega = np.pi * (np.arange(H_POINTS) + 0.5) / H_POINTS
    h = equivalent_h(des, np.exp(1j * omega))
    gain = np.linalg.norm(h, ord=2, axis=(1, 2))
    peak = int(np.argmax(gain))
    out: dict[str, Any] = {
        "scheme": des.scheme.model_dump(),
        "n_samples": des.n_samples,
        "states": {"plant": des.plant.n, "controller": des.controller.a.shape[0], "closed_loop": loop.order},
        "solvers": {name: sol.solver for name, sol in des.lqr.items()},
        "dare_residuals": {name: sol.residual for name, sol in des.lqr.items()},
        "spectral_radius": float(np.max(np.abs(eigs))),
        "eigenvalues": _pairs(eigs),
        "feedback_eigenvalues": _pairs(des.feedback_eigs),
        "estimator_eigenvalues": _pairs(des.estimator_eigs),
        "slowest_modes": slowest_modes(eigs, dt),
        "h": {
            "frequency_hz": (omega / (2 * np.pi * dt)).tolist(),
            "gain": gain.tolist(),
            "hinf": float(gain[peak]),
            "at_hz": float(omega[peak] / (2 * np.pi * dt)),
            "holds": bool(gain[peak] < 1.0),
        },
    }
    if des.scheme.mode == "ilc":
        carried = int(np.count_nonzero(~loop.reset))
        out["lifted"] = trial_to_trial(loop, des.n_samples) if carried <= LIFTED_STATES else {
            "carried_states": carried,
            "skipped": f"{carried} carried states, more than the {LIFTED_STATES} analysed (O(n^3) work: minutes)",
        }
    return out


def _pairs(z: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in z]


def slowest_modes(eigs: np.ndarray, dt: float, count: int = 6) -> list[dict[str, float]]:
    """The `count` modes of largest |z| (one of each conjugate pair), with frequency in Hz and the
    number of samples for the mode to decay by e (-1 / ln |z|)."""
    upper = eigs[eigs.imag >= -1e-12]
    order = np.argsort(-np.abs(upper))[:count]
    modes = []
    for z in upper[order]:
        radius = float(abs(z))
        modes.append({
            "re": float(z.real),
            "im": float(z.imag),
            "abs": radius,
            "frequency_hz": float(abs(np.angle(z)) / (2 * np.pi * dt)),
            "decay_samples": float(-1.0 / np.log(radius)) if 0 < radius < 1 else float("inf"),
        })
    return modes


def equivalent_h(des: Design, zs: np.ndarray) -> np.ndarray:
    """H(z) at the points zs, shape (len(zs), k, k) with k the channels of Phi."""
    builder = {
        ("ilc", 2): _h_ilc_two,
        ("rc", 2): _h_rc_two,
        ("rc", 1): _h_rc_one,
        ("ilc", 1): _h_ilc_one,
    }[(des.scheme.mode, des.scheme.models)]
    return builder(des, zs)


def _plant_response(des: Design, zs: np.ndarray) -> np.ndarray:
    p = des.plant
    return freqresp(p.a, p.b, p.c, p.d, zs)


def _h_from_loop(t: np.ndarray, d_w: float) -> np.ndarray:
    """H = I - (I + D_w T)^-1 T for a loop T from Phi's output to Phi's input."""
    eye = np.eye(t.shape[1])
    return eye - np.linalg.solve(eye + d_w * t, t)


def _h_ilc_two(des: Design, zs: np.ndarray) -> np.ndarray:
    """Section 3.1: L(z) = K (zI - F)^-1 Lo (27) maps e to u~; T = L P."""
    k, lo, f = des.gains["K"], des.gains["Lo"], des.gains["F"]
    l_z = freqresp(f, lo, k, np.zeros((k.shape[0], lo.shape[1])), zs)
    return _h_from_loop(l_z @ _plant_response(des, zs), des.internal_model.d_w)


def _h_rc_two(des: Design, zs: np.ndarray) -> np.ndarray:
    """Section 3.2: R(z) = -K (zI - F)^-1 Lo (36) maps v to u; T = P R."""
    k, lo, f = des.gains["K"], des.gains["Lo"], des.gains["F"]
    r_z = freqresp(f, lo, -k, np.zeros((k.shape[0], lo.shape[1])), zs)
    return _h_from_loop(_plant_response(des, zs) @ r_z, des.internal_model.d_w)


def _taps(gain: np.ndarray, n_samples: int, zs: np.ndarray, delays: np.ndarray, taps: np.ndarray) -> np.ndarray:
    """sum_j gain_j z^-delay_j over the chosen taps j of every channel: (len(zs), rows, channels).

    gain has one column (or row block) per internal-model state, ordered channel by channel.
    """
    channels = gain.shape[1] // n_samples
    g = gain.reshape(gain.shape[0], channels, n_samples)[:, :, taps]  # (rows, channels, taps)
    powers = zs[:, None] ** (-delays[None, :])  # (len(zs), taps)
    return np.einsum("rct,zt->zrc", g, powers)


def _h_rc_one(des: Design, zs: np.ndarray) -> np.ndarray:
    """Section 4.1. Tap j of the delay line holds its input delayed by N - j; tap 0 is the delay output.

    With x_hat = Xa u + Xe e and W = (I - K Xa + K Xe P)^-1: u = W (K_r0 out + J'(z) in),
    in = out + e, e = -P u, so H = (I + P W J')^-1 (I - P W K_r0).
    """
    n = des.n_samples
    plant = des.plant
    kr, kp, lp = des.gains["Kr"], des.gains["K"], des.gains["Lp"]
    a_o = plant.a - lp @ plant.c
    xa = freqresp(a_o, plant.b - lp @ plant.d, np.eye(plant.n), np.zeros((plant.n, plant.p)), zs)
    xe = freqresp(a_o, -lp, np.eye(plant.n), np.zeros((plant.n, plant.m)), zs)
    p_z = _plant_response(des, zs)
    eye_p = np.eye(plant.p)
    w = np.linalg.inv(eye_p - kp @ xa + kp @ xe @ p_z)
    taps = np.arange(1, n)
    j_prime = _taps(kr, n, zs, n - taps, taps)
    kr0 = kr.reshape(plant.p, plant.m, n)[:, :, 0]
    eye_m = np.eye(plant.m)
    pw = p_z @ w
    return np.linalg.solve(eye_m + pw @ j_prime, eye_m - pw @ kr0)


def _h_ilc_one(des: Design, zs: np.ndarray) -> np.ndarray:
    """Section 4.2. The delay output obeys out = z^-N out + L'(z) u~ with L'(z) = sum_j L_l[j] z^-(j+1)
    (cf. (45)); with u~ = T out from the plant and x_hat, H = (I - L' T)^-1.
    """
    n = des.n_samples
    plant = des.plant
    ll, llp = des.gains["L_l"], des.gains["L'_l"]
    d_w = des.internal_model.d_w
    dl = d_w * np.eye(plant.p)  # ILC has p = m
    mi = np.linalg.inv(np.eye(plant.m) - plant.d @ dl)
    x = freqresp(plant.a, plant.b @ dl - llp, np.eye(plant.n), np.zeros((plant.n, plant.m)), zs)
    p_z = _plant_response(des, zs)
    lhs = np.eye(plant.m) + mi @ p_z @ dl - mi @ plant.c @ x
    t = -np.linalg.solve(lhs, mi @ p_z)
    taps = np.arange(n)
    l_prime = _taps(ll.T, n, zs, taps + 1, taps).transpose(0, 2, 1)  # (len(zs), p, m)
    eye_p = np.eye(plant.p)
    return np.linalg.inv(eye_p - l_prime @ t)
