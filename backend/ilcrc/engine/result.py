"""The result of a run: per-trial metrics and the signals of every trial, one layout documented once.

Signal layout: r (N, m); y, e (trials, N, m); u (trials, N, p). y is the plant output, e the error
the controller saw (r - y - noise). MSE of trial k is the mean over its N samples of e^2 (per output
channel, and the mean over channels); effort is the mean of u^2; peak is max |e|.

A RunResult prints as one line and shows as a table in a notebook; `plot()` and `plot_trial(k)` draw it
(`presentation`, matplotlib imported there only when drawing).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["SIGNAL_UNITS", "AxisResult", "RunResult"]

SIGNAL_UNITS = {"t": "s", "r": "m", "y": "m", "e": "m", "u": "V"}
"""The units the engine reads its signals in (docs/design.md 4.5): positions in metres, the plant input as the drive
amplifier's command in volts, time in seconds. Exports state them; measured trials must come in them."""


@dataclass(frozen=True, repr=False)
class AxisResult:
    """One axis: metrics per trial (mse per channel (trials, m), effort and peak (trials,)) and signals."""

    name: str
    dt: float
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    e: np.ndarray
    design: dict[str, Any] = field(default_factory=dict)
    rig: dict[str, np.ndarray] | None = None
    """With rig effects (`rig.simulate`): "applied" the drive's output and "acting" the disturbances and
    friction on the axis (trials, N, p), "saturated" per trial the fraction of samples the drive clipped."""

    @property
    def mse_channels(self) -> np.ndarray:
        return np.mean(self.e**2, axis=1)

    @property
    def mse(self) -> np.ndarray:
        return self.mse_channels.mean(axis=1)

    @property
    def effort(self) -> np.ndarray:
        return np.mean(self.u**2, axis=(1, 2))

    @property
    def peak(self) -> np.ndarray:
        return np.max(np.abs(self.e), axis=(1, 2))

    def trial(self, k: int) -> dict[str, np.ndarray]:
        """Signals of trial k (0-based): r, y, u, e, each (N, channels)."""
        return {"r": self.r, "y": self.y[k], "u": self.u[k], "e": self.e[k]}

    def __repr__(self) -> str:
        trials, n, m = self.e.shape
        mse = self.mse
        return (
            f"<AxisResult {self.name}: {trials} trials of N={n}, m={m}, p={self.u.shape[2]}, dt={self.dt:g}; "
            f"MSE {mse[0]:.3e} -> {mse[-1]:.3e}>"
        )


@dataclass(frozen=True, repr=False)
class RunResult:
    """A run: `mse`, `effort`, `peak` per trial over all axes and channels, plus `axes` by name."""

    spec: dict[str, Any]
    axes: dict[str, AxisResult]
    timings: dict[str, float]
    engine_version: str

    @property
    def trials(self) -> int:
        return next(iter(self.axes.values())).e.shape[0]

    @property
    def mse(self) -> np.ndarray:
        """Mean over every output channel of every axis, per trial."""
        return np.concatenate([a.mse_channels for a in self.axes.values()], axis=1).mean(axis=1)

    @property
    def effort(self) -> np.ndarray:
        """Mean of u^2 over every input channel of every axis, per trial."""
        return np.concatenate([np.mean(a.u**2, axis=1) for a in self.axes.values()], axis=1).mean(axis=1)

    @property
    def peak(self) -> np.ndarray:
        return np.max([a.peak for a in self.axes.values()], axis=0)

    @property
    def saturated(self) -> np.ndarray | None:
        """Per trial the largest fraction of samples at which an axis's drive clipped (None: no rig)."""
        rigs = [a.rig["saturated"] for a in self.axes.values() if a.rig is not None]
        return np.max(rigs, axis=0) if rigs else None

    def summary(self) -> dict[str, float]:
        """First, final and least MSE, mean effort; with a saturating drive also the largest fraction of a
        trial it clipped ("saturated_fraction"), above one half a run that saturates most of a trial."""
        mse = self.mse
        out = {
            "final_mse": float(mse[-1]),
            "min_mse": float(mse.min()),
            "first_mse": float(mse[0]),
            "mean_effort": float(self.effort.mean()),
        }
        saturated = self.saturated
        if saturated is not None and saturated.max() > 0:
            out["saturated_fraction"] = float(saturated.max())
        return out

    def __repr__(self) -> str:
        from .presentation import text

        return text(self)

    def _repr_html_(self) -> str:
        from .presentation import html_table

        return html_table(self)

    def plot(self, *, per_axis: bool = False, ax: Axes | None = None) -> Figure:
        """MSE per trial on a log axis (Figures 15-21), one curve per axis too if `per_axis`; into `ax` if
        given. Returns the figure."""
        from .presentation import plot_mse

        return plot_mse(self, per_axis=per_axis, ax=ax)

    def plot_trial(self, k: int = -1, *, axes: Sequence[str] | None = None) -> Figure:
        """Trial k (0-based, -1 the last) of each axis (or of `axes`): r and y, e, u against time."""
        from .presentation import plot_trial

        return plot_trial(self, k, axes=axes)

    def to_json(self, *, signals: bool = False) -> dict[str, Any]:
        """JSON-ready dict: "mse" per trial plus per-axis detail; trial signals only if asked."""
        axes = {}
        for name, axis in self.axes.items():
            entry: dict[str, Any] = {
                "dt": axis.dt,
                "mse": axis.mse.tolist(),
                "mse_channels": axis.mse_channels.tolist(),
                "effort": axis.effort.tolist(),
                "peak": axis.peak.tolist(),
                "design": axis.design,
            }
            if signals:
                entry |= {"r": axis.r.tolist(), "y": axis.y.tolist(), "u": axis.u.tolist(), "e": axis.e.tolist()}
            axes[name] = entry
        return {
            "engine_version": self.engine_version,
            "spec": self.spec,
            "trials": self.trials,
            "mse": self.mse.tolist(),
            "effort": self.effort.tolist(),
            "peak": self.peak.tolist(),
            "summary": self.summary(),
            "timings": self.timings,
            "axes": axes,
        }
