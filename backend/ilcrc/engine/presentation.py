"""How a run reads: the short text and HTML of a `RunResult`, its figures, and several runs on one axis.

The figures are the paper's: MSE per trial on a log axis (Figures 15-21) and one trial's r, y, e, u.
matplotlib is imported inside the plotting functions only, so that a result prints without it.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .result import RunResult

__all__ = [
    "analysis_text",
    "compare",
    "html_table",
    "mse_rows",
    "mse_table",
    "plot_mse",
    "plot_trial",
    "saturation_note",
    "scheme_key",
    "shown_trials",
    "text",
]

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


def mse_table(result: RunResult) -> str:
    """A text table of MSE at trials 1, 10, 50 and the last: all axes, and each axis when there are several."""
    names = list(result.axes) if len(result.axes) > 1 else []
    lines = [f"{'trial':>6}  {'MSE':>10}" + "".join(f"  {'axis ' + n:>10}" for n in names)]
    for k, total, axes in mse_rows(result):
        lines.append(f"{k:>6}  {total:>10.3e}" + "".join(f"  {axes[n]:>10.3e}" for n in names))
    return "\n".join(lines)


def analysis_text(report: dict[str, Any], *, modes: int = 4) -> str:
    """`analysis.analyse`'s report for a reader: per design (axes with the same design together) the states,
    the Riccati solvers, ||H||_inf against 1 (condition (18)), for ILC the lifted trial map's rho and 2-norm,
    and the slowest closed-loop modes with their frequency and decay (to 1/e) in trials or periods."""
    groups: list[tuple[list[str], dict[str, Any]]] = []
    for name, entry in report["axes"].items():
        same = next((g for g in groups if g[1] is entry or g[1] == entry), None)
        if same is None:
            groups.append(([name], entry))
        else:
            same[0].append(name)
    return "\n\n".join(_design_block(names, entry, modes) for names, entry in groups)


def _design_block(names: list[str], a: dict[str, Any], modes: int) -> str:
    s, n = a["scheme"], a["n_samples"]
    if "family" in s:
        return _baseline_block(names, a)
    unit = "trials" if s["mode"] == "ilc" else "periods"
    states = a["states"]
    axes = "axis " + names[0] if len(names) == 1 else f"axes {', '.join(names)} (one design)"
    solvers = ", ".join(f"{k} {v}" for k, v in a["solvers"].items())
    residual = max(a["dare_residuals"].values(), default=0.0)
    h = a["h"]
    h_line = (
        f"  ‖H‖∞           not analysed: {h['skipped']}"
        if "skipped" in h
        else f"  ‖H‖∞           {h['hinf']:.4f} at {h['at_hz']:.2f} Hz: "
        + (
            "< 1, the sufficient condition (18) holds"
            if h["holds"]
            else "≥ 1, the sufficient condition (18) is not met"
        )
    )
    lines = [
        f"{axes}: {s['mode']} models={s['models']} {s['error_path']}, N = {n}",
        f"  states         plant {states['plant']}, controller {states['controller']}, "
        f"closed loop {states['closed_loop']}",
        f"  solvers        {solvers} (largest DARE residual {residual:.1e})",
        h_line,
    ]
    lifted = a.get("lifted")
    if lifted is not None and "skipped" in lifted:
        lines.append(f"  lifted map     not analysed: {lifted['skipped']}")
    elif lifted is not None:
        lines.append(
            f"  lifted map     ρ = {lifted['error_spectral_radius']:.6f} on the errors, "
            f"‖·‖₂ = {lifted['error_map_norm']:.4f}: "
            + ("converges" if lifted["converges"] else "does not converge")
            + (", monotonically" if lifted["monotonic"] else ", not monotonically")
        )
        lines.append(
            f"                 (ρ = {lifted['spectral_radius']:.6f}, ‖·‖₂ = {lifted['state_map_norm']:.4f} "
            f"over all {lifted['carried_states']} carried states)"
        )
    lines.append(f"  spectral radius {a['spectral_radius']:.6f}; slowest modes:")
    lines.append(f"    {'|z|':>10}  {'Hz':>8}  {'decay (' + unit + ')':>16}")
    for mode in a["slowest_modes"][:modes]:
        decay = mode["decay_samples"] / n
        lines.append(f"    {mode['abs']:>10.6f}  {mode['frequency_hz']:>8.2f}  {decay:>16.4g}")
    return "\n".join(lines)


def _baseline_block(names: list[str], a: dict[str, Any]) -> str:
    """A baseline family: the map it iterates, its spectral radius and 2-norm, and what they mean."""
    c = a["condition"]
    axes = "axis " + names[0] if len(names) == 1 else f"axes {', '.join(names)} (one design)"
    verdict = ("converges" if c["converges"] else "does not converge") + (
        ", monotonically" if c["monotonic"] else ", not monotonically"
    )
    return (
        f"{axes}: {a['scheme']['family']} ({a['scheme']['mode']}), N = {a['n_samples']}\n"
        f"  {c['map']:<14} ρ = {c.get('q_spectral_radius', c['spectral_radius']):.6f}, "
        f"‖·‖₂ = {c.get('q_norm', c['norm']):.4f}: {verdict}"
    )
