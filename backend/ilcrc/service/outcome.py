"""A finished engine run as rows for the store, built in the worker process (compression runs there)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ilcrc.engine import RunResult

from .codec import pack

__all__ = ["Outcome", "outcome_of"]


@dataclass(frozen=True)
class Outcome:
    """Rows for `run_axes`, `trials` and `trial_axes` (trial numbers 1-based), plus the summary (the
    engine's, and `slowest_mode`: the largest |z| of the designs' slowest closed-loop modes, None for a
    result whose designs report none)."""

    engine_version: str
    summary: dict[str, float | None]
    axes: list[dict[str, Any]]
    trials: list[dict[str, Any]]
    trial_axes: list[dict[str, Any]]


def outcome_of(result: RunResult) -> Outcome:
    """Metrics and compressed signals of every trial of `result`."""
    axes, trial_axes = [], []
    for name, axis in result.axes.items():
        axes.append(
            {
                "axis": name,
                "dt": float(axis.dt),
                "samples": axis.r.shape[0],
                "outputs": axis.r.shape[1],
                "inputs": axis.u.shape[2],
                "r": pack(axis.r),
            }
        )
        mse, channels, effort, peak = axis.mse, axis.mse_channels, axis.effort, axis.peak
        for k in range(result.trials):
            trial_axes.append(
                {
                    "trial": k + 1,
                    "axis": name,
                    "mse": float(mse[k]),
                    "mse_channels": channels[k].tolist(),
                    "effort": float(effort[k]),
                    "peak": float(peak[k]),
                    "y": pack(axis.y[k]),
                    "u": pack(axis.u[k]),
                    "e": pack(axis.e[k]),
                }
            )
    trials = [
        {"trial": k + 1, "mse": float(m), "effort": float(f), "peak": float(p)}
        for k, (m, f, p) in enumerate(zip(result.mse, result.effort, result.peak, strict=True))
    ]
    modes = [a.design["slowest_mode"] for a in result.axes.values() if "slowest_mode" in a.design]
    summary = result.summary() | {"slowest_mode": max(modes) if modes else None}
    return Outcome(result.engine_version, summary, axes, trials, trial_axes)
