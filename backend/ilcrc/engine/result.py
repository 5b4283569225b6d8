"""The result of a run: per-trial metrics and the signals of every trial, one layout documented once.

Signal layout: r (N, m); y, e (trials, N, m); u (trials, N, p). y is the plant output, e the error
the controller saw (r - y - noise). MSE of trial k is the mean over its N samples of e^2 (per output
channel, and the mean over channels); effort is the mean of u^2; peak is max |e|.

A RunResult prints as one line and shows as a table in a notebook; `plot()` and `plot_trial(k)` draw it, and
`compare(results)` draws several runs on one axis: the figures are the paper's, MSE per trial on a log axis
(Figures 15-21) and one trial's r, y, e, u. matplotlib is imported only when drawing, so that a result prints
without it.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "SIGNAL_UNITS",
    "AxisResult",
    "RunResult",
    "compare",
    "html_table",
    "mse_rows",
    "plot_mse",
    "plot_trial",
    "saturation_note",
    "scheme_key",
    "shown_trials",
    "text",
]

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
    unseen: int = 0
    """The last `unseen` input samples of a trial reach no error of that trial: ILC's with a strictly proper plant
    (d, the relative degree; the reset erases their effect), 0 for RC, whose next period sees them."""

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

    @property
    def unseen_input(self) -> np.ndarray:
        """The input on the samples no error of its trial sees, (trials, unseen, p): nothing corrects it, so it
        drifts (docs/design.md, section 4.3)."""
        return self.u[:, self.u.shape[1] - self.unseen :, :]

    @property
    def seen_effort(self) -> np.ndarray:
        """The effort of each trial with the input on the unseen samples taken as 0 (the same N in the mean, so
        it compares with the exact tracker's, which is 0 there)."""
        _, n, p = self.u.shape
        return np.sum(self.u[:, : n - self.unseen, :] ** 2, axis=(1, 2)) / (n * p)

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
    def seen_effort(self) -> np.ndarray:
        """`effort` with each axis's unseen input samples taken as 0 (`AxisResult.seen_effort`), per trial."""
        weights = np.array([a.u.shape[2] for a in self.axes.values()], dtype=float)
        return np.average([a.seen_effort for a in self.axes.values()], axis=0, weights=weights)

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
        return text(self)

    def _repr_html_(self) -> str:
        return html_table(self)

    def plot(self, *, per_axis: bool = False, ax: Axes | None = None) -> Figure:
        """MSE per trial on a log axis (Figures 15-21), one curve per axis too if `per_axis`; into `ax` if
        given. Returns the figure."""
        return plot_mse(self, per_axis=per_axis, ax=ax)

    def plot_trial(self, k: int = -1, *, axes: Sequence[str] | None = None) -> Figure:
        """Trial k (0-based, -1 the last) of each axis (or of `axes`): r and y, e, u against time."""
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
                "seen_effort": axis.seen_effort.tolist(),
                "unseen_samples": axis.unseen,
                "unseen_input": axis.unseen_input[-1].tolist(),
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


TABLE_TRIALS = (1, 10, 50)
"""Trials (1-based) whose MSE the summaries show, with the last."""


def scheme_key(result: RunResult) -> str:
    """mode-models-error_path of the result's spec, e.g. ilc-2-current."""
    s = result.spec["scheme"]
    return f"{s['mode']}-{s['models']}-{s['error_path']}"


def shown_trials(trials: int) -> list[int]:
    """The 1-based trials of TABLE_TRIALS that the run has, and its last."""
    return sorted({k for k in TABLE_TRIALS if k <= trials} | {trials})


def text(result: RunResult) -> str:
    """One line: scheme, axes, trials, MSE of the first and final trial, minimum, time taken; and a drive
    that saturated for most of a trial."""
    mse = result.mse
    note = saturation_note(result)
    warning = f"; {note}" if note else ""
    return (
        f"<RunResult {scheme_key(result)}: axes {', '.join(result.axes)}, {result.trials} trials, "
        f"MSE {mse[0]:.3e} (trial 1) -> {mse[-1]:.3e} (trial {result.trials}), min {mse.min():.3e}; "
        f"design {result.timings.get('design_s', float('nan')):.2f} s, "
        f"simulation {result.timings.get('simulate_s', float('nan')):.2f} s{warning}>"
    )


def saturation_note(result: RunResult) -> str:
    """ "the drive saturated for 92 % of trial 180 (over half of 150 trials)" when a rig's drive clipped for
    more than half of some trial; "" otherwise."""
    saturated = result.saturated
    if saturated is None or saturated.max() <= 0.5:
        return ""
    return (
        f"the drive saturated for {saturated.max():.0%} of trial {int(saturated.argmax()) + 1} "
        f"(over half of {int(np.sum(saturated > 0.5))} trials)"
    )


def mse_rows(result: RunResult) -> list[tuple[int, float, dict[str, float]]]:
    """(trial, MSE over all axes, MSE per axis) at `shown_trials`."""
    per_axis = {name: axis.mse for name, axis in result.axes.items()}
    mse = result.mse
    return [
        (k, float(mse[k - 1]), {n: float(v[k - 1]) for n, v in per_axis.items()}) for k in shown_trials(result.trials)
    ]


def html_table(result: RunResult) -> str:
    """An HTML table for notebooks: MSE per axis at trials 1, 10, 50 and the last."""
    names = list(result.axes)
    head = "".join(f"<th>{html.escape(n)}</th>" for n in ["trial", "MSE (all axes)", *[f"axis {n}" for n in names]])
    body = "".join(
        f"<tr><td>{k}</td><td>{total:.3e}</td>" + "".join(f"<td>{axes[n]:.3e}</td>" for n in names) + "</tr>"
        for k, total, axes in mse_rows(result)
    )
    caption = html.escape(f"{scheme_key(result)}: {result.trials} trials, axes {', '.join(names)}")
    return f"<table><caption>{caption}</caption><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def plot_mse(result: RunResult, *, per_axis: bool = False, ax: Axes | None = None) -> Figure:
    """MSE per trial on a log axis (the paper's Figures 15-21); `per_axis` adds one curve per axis."""
    fig, ax = _axes(ax)
    trials = np.arange(1, result.trials + 1)
    ax.semilogy(trials, result.mse, label="all axes" if per_axis else scheme_key(result))
    if per_axis:
        for name, axis in result.axes.items():
            ax.semilogy(trials, axis.mse, "--", label=f"axis {name}")
        ax.legend()
    _label(ax, f"{scheme_key(result)}: MSE per trial")
    return fig


def compare(
    results: Sequence[RunResult] | Mapping[str, RunResult], *, ax: Axes | None = None, title: str | None = None
) -> Figure:
    """Several runs' MSE per trial on one log axis with a legend: labels are the mapping's keys, or the schemes."""
    labelled = list(results.items()) if isinstance(results, Mapping) else [(scheme_key(r), r) for r in results]
    if not labelled:
        raise ValueError("compare needs at least one result")
    fig, ax = _axes(ax)
    for label, result in labelled:
        ax.semilogy(np.arange(1, result.trials + 1), result.mse, label=label)
    ax.legend()
    _label(ax, title or "MSE per trial")
    return fig


def plot_trial(result: RunResult, k: int = -1, *, axes: Sequence[str] | None = None) -> Figure:
    """Trial k (0-based as `AxisResult.trial`; -1 the last) of each axis: r and y, e, u against time."""
    import matplotlib.pyplot as plt

    index = range(result.trials)[k]  # IndexError for a trial the run does not have
    names = list(result.axes) if axes is None else list(axes)
    fig, grid = plt.subplots(3, len(names), sharex=True, squeeze=False, figsize=(4 * len(names) + 1, 6))
    for col, name in enumerate(names):
        axis = result.axes[name]
        sig = axis.trial(index)
        t = np.arange(axis.r.shape[0]) * axis.dt
        grid[0, col].plot(t, sig["r"], "k--", label="r")
        grid[0, col].plot(t, sig["y"], label="y")
        grid[1, col].plot(t, sig["e"])
        grid[2, col].plot(t, sig["u"])
        grid[0, col].set_title(f"axis {name}, trial {index + 1}")
        grid[0, col].legend(loc="best")
        grid[2, col].set_xlabel("time (s)")
        for row, what in enumerate(("r, y", "e", "u")):
            grid[row, col].set_ylabel(what)
            grid[row, col].grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def _axes(ax: Axes | None) -> tuple[Any, Any]:
    if ax is not None:
        return ax.figure, ax
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(6, 4))


def _label(ax: Any, title: str) -> None:
    ax.set_xlabel("trial")
    ax.set_ylabel("MSE")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
