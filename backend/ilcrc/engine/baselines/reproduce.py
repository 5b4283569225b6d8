"""`ilcrc reproduce --baselines`: each baseline family and each band-limited variant of the paper's family on
the gantry, in the conditions of `engine.reproduce`, as rows of its trends table and curves of its overlay."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..defaults import VARIANTS
from ..riccati import solutions
from ..run import design_axes, run
from .family import registered

__all__ = ["HARMONICS", "band_limited_rows", "baseline_rows", "curve_summary"]

HARMONICS = (30, 50)
"""The band-limited models compared: H = 30 (15 Hz) lies below both slow frequencies of the gantry, RC's 17 Hz
and ILC's 25.5 Hz (harmonic h is h / (N dt) = h x 0.5 Hz at N = 200, 100 Hz); H = 50 (25 Hz) only below 25.5 Hz."""
CONVERGED = 1e-2
"""As `engine.reproduce.CONVERGED`: the first trial whose MSE is at most this times the first trial's."""

Log = Callable[[str], None]


def curve_summary(mse: np.ndarray, effort: np.ndarray) -> dict[str, Any]:
    """MSE at trials 1, 10, 50 and the last, the final MSE, mean effort, trials to converge, largest rise."""
    below = np.flatnonzero(mse <= CONVERGED * mse[0])
    running_min = np.minimum.accumulate(mse)
    return {
        "mse": mse.tolist(),
        "mse_at": {str(k): float(mse[k - 1]) for k in (1, 10, 50, len(mse)) if k <= len(mse)},
        "final_mse": float(mse[-1]),
        "mean_effort": float(effort.mean()),
        "trials_to_converge": int(below[0] + 1) if below.size else None,
        "largest_rise": float(max(1.0, np.max(mse[1:] / running_min[:-1]))) if mse.size > 1 else 1.0,
    }


def baseline_rows(conditions: dict[str, dict[str, Any]], trials: int, log: Log) -> dict[str, dict[str, Any]]:
    """Per condition, per family with its default parameters: the curve summary, the convergence condition
    reported before the run (axis x; the three axes share one design) and the timings."""
    rows: dict[str, dict[str, Any]] = {name: {} for name in conditions}
    for family in (f.name for f in registered()):
        for name, extra in conditions.items():
            result = run({"scheme": {"family": family}, "trials": trials, **extra})
            rows[name][family] = curve_summary(result.mse, result.effort) | {
                "learning": result.spec["learning"],
                "condition": result.axes["x"].design["condition"],
                "timings": result.timings,
            }
            log(
                f"baseline {family} ({name}): MSE {result.mse[0]:.2e} -> {result.mse[-1]:.2e}, "
                f"design {result.timings['design_s']:.3f} s, simulation {result.timings['simulate_s']:.3f} s"
            )
    return rows


def band_limited_rows(
    conditions: dict[str, dict[str, Any]], trials: int, log: Log, analyse: Callable[[dict], dict]
) -> dict[str, dict[str, Any]]:
    """Per condition, per paper variant, the N-tap model and H in HARMONICS (same weights): the curve summary, the
    slowest closed-loop mode, for ILC the lifted trial map's spectral radius on the errors, the timings, and the
    design time from no remembered Riccati solution (`cold_design_s`, one axis)."""
    rows: dict[str, dict[str, Any]] = {name: {} for name in conditions}
    for variant in VARIANTS:
        for harmonics in (None, *HARMONICS):
            spec: dict[str, Any] = {"scheme": variant.scheme.model_dump(), "trials": trials}
            if harmonics is not None:
                spec["internal_model"] = {"harmonics": harmonics}
            solutions.forget()
            t0 = time.perf_counter()
            design_axes({**spec, "axes": {"x": {}}})
            cold = time.perf_counter() - t0
            report = analyse({**spec, "axes": {"x": {}}})["axes"]["x"]
            for name, extra in conditions.items():
                result = run({**spec, **extra})
                slowest = report["slowest_modes"][0]
                lifted = report.get("lifted")
                rows[name][f"{variant.scheme.key} H={harmonics}"] = curve_summary(result.mse, result.effort) | {
                    "variant": variant.scheme.key,
                    "harmonics": harmonics,
                    "states_per_channel": result.axes["x"].r.shape[0] if harmonics is None else 2 * harmonics + 1,
                    "cold_design_s": cold,
                    "slowest_mode": {"abs": slowest["abs"], "frequency_hz": slowest["frequency_hz"]},
                    "lifted_error_radius": None if lifted is None else lifted.get("error_spectral_radius"),
                    "timings": result.timings,
                }
                log(
                    f"band-limited {variant.scheme.key} H={harmonics} ({name}): MSE {result.mse[0]:.2e} -> "
                    f"{result.mse[-1]:.2e}, design {result.timings['design_s']:.3f} s"
                )
    return rows
