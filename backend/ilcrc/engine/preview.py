"""The launch preview: what a design predicts before anything runs, cheap enough to follow a user's typing.

Per axis, from the design alone (no lifted map, no eigen-decomposition beyond the LQR's poles):

- the design rule of the spectral-factorisation structure: for one channel of Section 3.1 (the input-space
  internal model, D_w = 0) the LQR is the spectral factor of r |z^N - 1|^2 |a_p|^2 + q1 N |a_p|^2 + q2 (...),
  which depends on the internal model only through z^N, so for small q2 the bulk of the internal-model poles
  lie on |z|^N = w_minus, the smaller root of w^2 - (2 + c) w + 1 = 0:

      w_minus = ((2 + c) - sqrt((2 + c)^2 - 4)) / 2,   c = q1 N / r;

  `contraction` is that per-trial factor, `measured` the median |z|^N of the computed state-feedback poles
  and `share_on_circle` the fraction of them within 1 % of w_minus (docs/design.md says where it holds);
- the slowest closed-loop mode, as the run's design analysis defines it (`modes.closed_loop_modes`: of the
  state-feedback and the estimator poles together, with the part it belongs to), and the trials it needs to
  decay by 1/e, -1 / (N ln |z|);
- ||H||_inf against 1, the sufficient condition (18), as `analysis.h_check` computes it. It is sufficient, not
  necessary: the paper's own default weights have ||H||_inf > 1 on the gantry (1.9 for Section 3.1 with the
  current error) and converge, so `h["predicted"]` says what the predicted MSE did;

and the MSE per trial of the spec as it stands (the run it would launch), when N * trials * axes is within
`MSE_BUDGET` samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .analysis import h_check
from .controller import Design
from .modes import closed_loop_modes
from .problem import AxisProblem
from .run import Spec, design_axes, prepare, simulate_designs
from .threads import one_blas_thread

__all__ = ["MSE_BUDGET", "ON_CIRCLE", "preview", "w_minus"]

MSE_BUDGET = 400_000
"""Most samples (N x trials x axes) simulated for the predicted MSE curve: 120 000 at the gantry's defaults,
tens of milliseconds; beyond it the preview leaves the curve out and says so."""
ON_CIRCLE = 0.01
"""Relative tolerance on |z|^N within which a pole counts as on the circle |z|^N = w_minus."""


def w_minus(q1: float, r: float, n_samples: int) -> float:
    """The smaller root of w^2 - (2 + c) w + 1 = 0, c = q1 N / r: the per-trial contraction of the bulk of
    the internal-model modes (written as 2 / ((2 + c) + sqrt(c (4 + c))) to keep its digits for large c)."""
    c = q1 * n_samples / r
    return float(2.0 / ((2.0 + c) + np.sqrt(c * (4.0 + c))))


def _scalar(weight: float | list[float]) -> float | None:
    """A weight's value when it is q I (a list of equal values counts), else None."""
    values = np.atleast_1d(np.asarray(weight, dtype=float))
    return float(values[0]) if np.all(values == values[0]) else None


def _rule(problem: AxisProblem, des: Design) -> dict[str, Any]:
    """The w_minus rule for this design beside the computed state-feedback poles."""
    n = des.n_samples
    radii = np.abs(des.feedback_eigs) ** n
    _, weights, _ = problem.design_inputs()  # design_axes has refused a baseline family already
    q1, r = _scalar(weights.q1), _scalar(weights.r)
    out: dict[str, Any] = {
        "measured": float(np.median(radii)),
        "c": None,
        "contraction": None,
        "share_on_circle": None,
    }
    if q1 is None or r is None:
        out["why_not"] = "q1 or r is a diagonal of unequal values: the rule is for Q1 = q1 I, R = r I"
        return out
    w = w_minus(q1, r, n)
    share = float(np.mean(np.abs(radii / w - 1.0) < ON_CIRCLE))
    out.update(c=q1 * n / r, contraction=w, share_on_circle=share)
    if des.scheme.mode != "ilc" or des.scheme.models != 2:
        out["why_not"] = (
            "derived for Section 3.1 (internal model in the input space, seen through z^N only); "
            "here the internal model sees the plant too, so its poles do not sit on one circle"
        )
    return out


def _slowest(des: Design) -> dict[str, Any]:
    """The design analysis's slowest closed-loop mode (`closed_loop_modes`), with its part, frequency, |z|^N
    (its factor per trial) and the trials it needs to decay by 1/e, -1 / (N ln |z|)."""
    (mode,) = closed_loop_modes(des.feedback_eigs, des.estimator_eigs, des.plant.dt, des.n_samples, count=1)
    return {
        "abs": mode["abs"],
        "frequency_hz": mode["frequency_hz"],
        "part": mode["part"],
        "per_trial": mode["abs"] ** des.n_samples,
        "decay_trials": mode["decay_trials"],
    }


def _hinf(des: Design) -> dict[str, Any]:
    """`h_check` without its 512-point curve: ||H||_inf, where, and whether it is below 1; `predicted` (what
    the predicted MSE curve did over the run's trials, "falls" or "does not fall") is set once it is simulated,
    else None."""
    kept = {key: value for key, value in h_check(des).items() if key not in ("frequency_hz", "gain")}
    return kept | {"predicted": None}


@one_blas_thread
def preview(spec: Spec) -> dict[str, Any]:
    """Per axis the w_minus rule, the slowest mode and ||H||_inf; the predicted MSE per trial when cheap."""
    resolved = prepare(spec)
    designed = design_axes(resolved)
    axes: dict[str, Any] = {}
    done: dict[int, dict[str, Any]] = {}
    for problem, des in designed:
        if id(des) not in done:
            done[id(des)] = {
                "n_samples": des.n_samples,
                "rule": _rule(problem, des),
                "slowest": _slowest(des),
                "h": _hinf(des),
            }
        axes[problem.name] = done[id(des)]
    samples = sum(problem.n_samples for problem, _ in designed) * resolved.spec.trials
    out: dict[str, Any] = {"axes": axes, "mse": None}
    if samples <= MSE_BUDGET:
        mse = simulate_designs(resolved.spec, designed).mse
        out["mse"] = mse.tolist()
        predicted = "falls" if mse[-1] < mse[0] else "does not fall"
        for axis in done.values():
            axis["h"]["predicted"] = predicted
    else:
        out["mse_skipped"] = f"{samples} samples to simulate, more than the preview's {MSE_BUDGET}: launch the run"
    return out
