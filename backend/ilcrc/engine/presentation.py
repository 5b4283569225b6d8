"""How the command line reads a run and a design: the MSE table of `ilcrc run` and the analysis report of
`ilcrc design` (a result's own text, HTML and figures are in `result`)."""

from __future__ import annotations

from typing import Any

from .result import RunResult, mse_rows

__all__ = ["analysis_text", "mse_table"]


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
