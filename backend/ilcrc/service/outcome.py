"""A finished engine run as rows for the store, built in the worker process (packing runs there)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ilcrc.engine import RunResult

from .codec import pack, pack_series

__all__ = ["METRICS", "SIGNALS", "Outcome", "outcome_of"]

SIGNALS = ("y", "u", "e")
"""The series of an axis that hold a trial's signals, (N, channels) per trial."""
METRICS = ("mse", "mse_channels", "effort", "peak")
"""The series of an axis that hold a trial's metrics (MSE per channel: (outputs,) per trial), in the order of
`/api/runs/{id}/metrics`."""


@dataclass(frozen=True)
class Outcome:
    """Rows for `run_axes`, `trials` (trial numbers 1-based) and `axis_series` (each holding every trial, the
    first one numbered 1), plus the summary (the engine's, and `slowest_mode`: the largest |z| of the designs'
    slowest closed-loop modes, None for a result whose designs report none)."""

    engine_version: str
    summary: dict[str, float | None]
    axes: list[dict[str, Any]]
    trials: list[dict[str, Any]]
    series: list[dict[str, Any]]

    @property
    def blob_bytes(self) -> int:
        """The bytes of its references and series: most of what storing it writes."""
        return sum(len(axis["r"]) for axis in self.axes) + sum(len(row["data"]) for row in self.series)


def outcome_of(result: RunResult) -> Outcome:
    """Metrics and packed signals of every trial of `result`: per axis one blob per series."""
    axes, series = [], []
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
        series += [
            {"axis": name, "series": key, "first": 1, "trials": result.trials, "data": pack_series(getattr(axis, key))}
            for key in (*SIGNALS, *METRICS)
        ]
    trials = [
        {"trial": k + 1, "mse": float(m), "effort": float(f), "peak": float(p)}
        for k, (m, f, p) in enumerate(zip(result.mse, result.effort, result.peak, strict=True))
    ]
    modes = [a.design["slowest_mode"] for a in result.axes.values() if "slowest_mode" in a.design]
    summary = result.summary() | {"slowest_mode": max(modes) if modes else None}
    return Outcome(result.engine_version, summary, axes, trials, series)
