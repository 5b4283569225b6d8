"""Hara's plug-in repetitive controller on the documented stabilising feedback loop (`feedback`), run without
reset like the paper's RC.

The RC signal w is added to the error the feedback controller regulates (eps = e + w, u = C_fb(z) eps) and
learns from the error of the previous period through a Q-filter and a learning filter with phase lead:

    w = z^-N Q(z) (w + gamma z^lead e),    Q(z) = sum_{j=-M..M} q_j z^j  (`qfilter`; Q = 1 without cut-off),

i.e. w(t) = sum_j q_j [w(t - N + j) + gamma e(t - N + lead + j)]: causal when lead + M <= N - 1. Realised in
direct form II per channel, g = e + z^-N Q g and w = gamma z^(lead - N) Q g, on a shift register of the last
N + M values of g. Convergence (Hara's sufficient condition): with T(z) = (I + P C_fb)^-1 P C_fb the map from w
to y, sup_w ||Q (I - gamma z^lead T)|| < 1 on the unit circle, and the closed loop must be Schur.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..closed_loop import close_loop
from ..controller import Controller
from ..errors import DesignError
from ..freqresp import freqresp
from ..plants import Plant
from .family import LoopLaw
from .feedback import Feedback, feedback
from .learning import PlugInRc
from .qfilter import fir, half_width, response

__all__ = ["check", "condition", "law", "memory", "plug_in_controller", "taps_of"]

POINTS = 512
"""Frequencies on the unit circle at which the convergence condition is evaluated (midpoints)."""


def taps_of(params: PlugInRc, dt: float) -> np.ndarray:
    """The Q-filter's taps (just [1] without a cut-off)."""
    return np.ones(1) if params.q_cutoff_hz is None else fir(params.q_cutoff_hz, dt)


def memory(taps: np.ndarray, gamma: float, lead: int, n_samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One channel of the RC memory, e to w, as (A, B, C) on the register h(i) = g(t - 1 - i), i < N + M."""
    half = taps.size // 2
    if lead + half > n_samples - 1:
        raise DesignError(
            "learning.lead",
            f"lead {lead} plus the Q-filter's half-width {half} must be at most N - 1 = {n_samples - 1} (causality)",
        )
    size = n_samples + half
    j = np.arange(-half, half + 1)
    q_row, w_row = np.zeros(size), np.zeros(size)
    np.add.at(q_row, n_samples - j - 1, taps)
    np.add.at(w_row, n_samples - lead - j - 1, gamma * taps)
    a = np.eye(size, k=-1)
    a[0] = q_row
    b = np.zeros((size, 1))
    b[0, 0] = 1.0
    return a, b, w_row[None, :]


def plug_in_controller(plant: Plant, n_samples: int, params: PlugInRc) -> tuple[Controller, Feedback]:
    """The controller from e to u: the RC memory of every output channel, then the feedback controller on
    eps = e + w. States [memories; x_hat]; nothing is reset."""
    fb = feedback(plant)
    a_m, b_m, c_m = memory(taps_of(params, plant.dt), params.gamma, params.lead, n_samples)
    eye = np.eye(plant.m)
    a_w, b_w, c_w = np.kron(eye, a_m), np.kron(eye, b_m), np.kron(eye, c_m)
    size = a_w.shape[0]
    controller = Controller(
        a=np.block([[a_w, np.zeros((size, plant.n))], [fb.b @ c_w, fb.a]]),
        b=np.vstack([b_w, fb.b]),
        c=np.hstack([np.zeros((plant.p, size)), fb.c]),
        d=np.zeros((plant.p, plant.m)),
        reset=np.zeros(size + plant.n, bool),
        delay_lines=(),
    )
    return controller, fb


def condition(plant: Plant, controller: Controller, fb: Feedback, params: PlugInRc) -> dict[str, Any]:
    """Hara's condition sup ||Q (I - gamma z^lead T)|| < 1 (where, in Hz, its peak is) and the closed loop's
    spectral radius, for the design model."""
    omega = np.pi * (np.arange(POINTS) + 0.5) / POINTS
    zs = np.exp(1j * omega)
    inner = close_loop(
        plant,
        Controller(
            a=fb.a, b=fb.b, c=fb.c, d=np.zeros((plant.p, plant.m)), reset=np.zeros(plant.n, bool), delay_lines=()
        ),
    )
    # T: w enters like -r (eps = e + w = r - y + w), so y from w is the response of y to r
    y_of_r = freqresp(inner.a, inner.bw[:, : plant.m], inner.c[: plant.m], inner.dw[: plant.m, : plant.m], zs)
    q = response(taps_of(params, plant.dt), zs)
    lead = zs**params.lead
    gain = np.linalg.norm(
        q[:, None, None] * (np.eye(plant.m) - params.gamma * lead[:, None, None] * y_of_r), ord=2, axis=(1, 2)
    )
    peak = int(np.argmax(gain))
    radius = float(np.max(np.abs(np.linalg.eigvals(close_loop(plant, controller).a))))
    return {
        "map": "Q(I - gamma z^lead T)",
        "norm": float(gain[peak]),
        "at_hz": float(omega[peak] / (2 * np.pi * plant.dt)),
        "spectral_radius": radius,
        "feedback_radius": float(np.max(np.abs(np.linalg.eigvals(inner.a)))),
        "converges": bool(radius < 1.0 and gain[peak] < 1.0),
        "monotonic": bool(gain[peak] < 1.0),
    }


def law(plant: Plant, n_samples: int, params: PlugInRc) -> LoopLaw:
    """The family's design: `plug_in_controller` and Hara's `condition` for the design model."""
    controller, fb = plug_in_controller(plant, n_samples, params)
    return LoopLaw(controller=controller, condition=condition(plant, controller, fb, params))


def check(plant: Plant, n_samples: int, params: PlugInRc) -> None:
    """The lead plus the Q-filter's half-width within N - 1 (the plug-in RC must stay causal)."""
    half = 0 if params.q_cutoff_hz is None else half_width(params.q_cutoff_hz, plant.dt)
    if params.lead + half > n_samples - 1:
        raise DesignError(
            "learning.lead",
            f"lead {params.lead} plus the Q-filter's half-width {half} must be at most N - 1 = {n_samples - 1}"
            " (the plug-in RC must stay causal)",
        )
