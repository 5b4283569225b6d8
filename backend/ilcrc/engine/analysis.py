"""Analysis of a design: closed-loop spectrum and slowest modes, the equivalent system H(z) with the
sufficient condition (18), and, for ILC, the lifted trial-to-trial map.

H(z) is the transfer from the output of the delay chain z^-N inside the real internal model Phi to
its input, the rest of the loop closed (r = 0), so that the loop is the feedback connection of
z^-N I and H (Section 2, after Hara et al. [3]). With T the loop from Phi's output back to Phi's
input and D_w of (24), H = I - (I + D_w T)^-1 T; this is (28) (D_w = 0) and (30) (D_w = 1) for
Section 3.1 with T = L P, and (19) and its current-error form for Section 3.2 with T = P R.
Section 4.1 reads every tap of the delay line (u = K_r x_r + K x_hat) and Section 4.2 injects into
every tap (x_l+ = A_l x_l + L_l u~), so their H carries the FIR of those taps. Each structure computes
its own H (`structures`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .baselines.run import analyse_baseline
from .closed_loop import close_loop
from .controller import Design
from .lifted import relative_degree, trial_to_trial
from .modes import closed_loop_modes
from .rig.effects import Saturation
from .run import Spec, design_axes, prepare
from .structures import structure_of
from .threads import one_blas_thread

__all__ = ["H_POINTS", "LIFTED_STATES", "analyse", "equivalent_h", "h_check"]

H_POINTS = 512
"""Frequencies on the unit circle at which ||H|| is evaluated (midpoints, so z = 1 is avoided)."""
LIFTED_STATES = 1600
"""Largest carried state (N p per internal model) whose lifted trial map is analysed: its eigen- and
singular-value decompositions are O(n^3), about 15 s at 1600 states here and minutes beyond."""


@one_blas_thread
def analyse(spec: Spec) -> dict[str, Any]:
    """Per axis: eigenvalues, slowest modes, ||H||_inf < 1 check, and for ILC the lifted map; for a baseline
    family its convergence condition (`baselines.run.design_baseline`)."""
    resolved = prepare(spec)
    if resolved.spec.baseline:
        return analyse_baseline(resolved)
    report: dict[str, Any] = {}
    done: dict[int, dict[str, Any]] = {}
    for problem, des in design_axes(resolved):
        if id(des) not in done:
            done[id(des)] = _analyse_design(des)
        report[problem.name] = done[id(des)]
    return {"axes": report}


def _analyse_design(des: Design) -> dict[str, Any]:
    loop = close_loop(des.plant, des.controller)
    eigs = np.concatenate([des.feedback_eigs, des.estimator_eigs])  # the closed loop's, by separation
    out: dict[str, Any] = {
        "scheme": {"mode": des.scheme.mode, "models": des.scheme.models, "error_path": des.scheme.error_path},
        "n_samples": des.n_samples,
        "states": {"plant": des.plant.n, "controller": des.controller.a.shape[0], "closed_loop": loop.order},
        "solvers": {name: sol.solver for name, sol in des.lqr.items()},
        "dare_residuals": {name: sol.residual for name, sol in des.lqr.items()},
        "spectral_radius": float(np.max(np.abs(eigs))),
        "eigenvalues": _pairs(eigs),
        "feedback_eigenvalues": _pairs(des.feedback_eigs),
        "estimator_eigenvalues": _pairs(des.estimator_eigs),
        "slowest_modes": closed_loop_modes(des.feedback_eigs, des.estimator_eigs, des.plant.dt, des.n_samples),
        "h": h_check(des),
    }
    if des.scheme.mode == "ilc":
        out["unseen_input"] = {
            "samples": relative_degree(des.plant, des.n_samples),
            "saturation_limit": Saturation().limit,
            "why": "the last samples' input reaches no error of its trial and the reset erases its effect, so nothing "
            "corrects it (the lifted map's mode at 1): it drifts to where learning leaves it",
        }
        carried = int(np.count_nonzero(~loop.reset))
        out["lifted"] = (
            trial_to_trial(loop, des.n_samples)
            if carried <= LIFTED_STATES
            else {
                "carried_states": carried,
                "skipped": f"{carried} carried states, more than the {LIFTED_STATES} analysed (O(n^3) work: minutes)",
            }
        )
    return out


def h_check(des: Design) -> dict[str, Any]:
    """||H(e^jw)|| on `H_POINTS` frequencies, its peak ||H||_inf and whether it is below 1 (condition (18)); the
    band-limited model has no N-sample delay to cut the loop at, so it has no H."""
    if des.internal_model.harmonics is not None:
        return {"skipped": "H(z) is the loop cut at the N-sample delay of Phi; the band-limited model has none"}
    dt = des.plant.dt
    omega = np.pi * (np.arange(H_POINTS) + 0.5) / H_POINTS
    gain = np.linalg.norm(equivalent_h(des, np.exp(1j * omega)), ord=2, axis=(1, 2))
    peak = int(np.argmax(gain))
    return {
        "frequency_hz": (omega / (2 * np.pi * dt)).tolist(),
        "gain": gain.tolist(),
        "hinf": float(gain[peak]),
        "at_hz": float(omega[peak] / (2 * np.pi * dt)),
        "holds": bool(gain[peak] < 1.0),
    }


def _pairs(z: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in z]


def equivalent_h(des: Design, zs: np.ndarray) -> np.ndarray:
    """H(z) at the points zs, shape (len(zs), k, k) with k the channels of Phi."""
    return structure_of(des.scheme.mode, des.scheme.models).equivalent_h(des, zs)
