"""`ilcrc reproduce`: the seven variants of Figures 15-21 on the gantry, their figures, and the four
trends of Section 5 computed from the runs (not asserted): whether each holds in simulation."""

from __future__ import annotations

import functools
import importlib.util
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import analyse
from .baselines.reproduce import band_limited_rows, baseline_rows
from .baselines.tables import band_limited_tables, baseline_tables
from .defaults import LAB_CONDITIONS, VARIANTS, Variant
from .errors import EngineError, SimulationError
from .result import RunResult
from .rig.effects import EFFECTS
from .run import run

__all__ = ["RIG_CONDITIONS", "Tune", "reproduce", "reproduce_rig", "trends"]

TREND_STATEMENTS = {
    "i": "ILC attains lower error than RC (resetting between trials)",
    "ii": "previous-error feedforward converges faster, with larger transients, than current-error feedback",
    "iii": "two internal models lead to slightly lower error than one",
    "iv": "two internal models need more control effort than one",
}
CONVERGED = 1e-2
"""Convergence speed: the first trial whose MSE is at most CONVERGED x the first trial's."""


CONDITIONS = {"nominal": {}, "lab": LAB_CONDITIONS}
"""Each variant runs on the design model ("nominal") and in lab conditions (model error and noise)."""


RIG_CONDITIONS: dict[str, dict[str, Any]] = {
    "none": {},
    **{name: {"rig": {name: {}}} for name in EFFECTS},
    "all": {"rig": {name: {} for name in EFFECTS}},
    "all + lab": {**LAB_CONDITIONS, "rig": {name: {} for name in EFFECTS}},
}
"""`reproduce --rig`: the design model with no effect, each rig effect alone at its default magnitude
(`rig.effects`), all of them, and all of them in lab conditions too."""


def reproduce(
    out: Path, *, trials: int = 200, log: Callable[[str], None] = lambda _: None, baselines: bool = False
) -> dict[str, Any]:
    """Run the seven variants, write fig15..fig21.png, overlay.png, trends.json and trends.md to `out`.
    matplotlib (the `plots` extra) is checked first, so that a missing one is said before minutes of runs.
    `baselines`: also the classical families and the band-limited variants (`baselines.reproduce`), in the
    overlay and the tables."""
    if importlib.util.find_spec("matplotlib") is None:
        raise EngineError("", "ilcrc reproduce draws its figures with matplotlib: pip install 'ilcrc[plots]'")
    out.mkdir(parents=True, exist_ok=True)
    runs: dict[str, dict[str, dict[str, Any]]] = {name: {} for name in CONDITIONS}
    for variant in VARIANTS:
        spec = {"scheme": variant.scheme.model_dump(), "trials": trials}
        report = analyse({**spec, "axes": {"x": {}}})["axes"]["x"]  # the three axes share one design
        for name, extra in CONDITIONS.items():
            result = run({**spec, **extra})
            runs[name][variant.scheme.key] = _row(
                variant, result.mse, result.effort, result.peak, report, result.timings
            )
            log(
                f"fig {variant.figure} {variant.scheme.key} ({name}): MSE {result.mse[0]:.2e} -> "
                f"{result.mse[-1]:.2e}, design {result.timings['design_s']:.2f} s, "
                f"simulation {result.timings['simulate_s']:.2f} s"
            )
    summary: dict[str, Any] = {
        "trials": trials,
        "conditions": CONDITIONS,
        "variants": runs,
        "trends": {name: trends(rows) for name, rows in runs.items()},
    }
    if baselines:
        summary["baselines"] = baseline_rows(CONDITIONS, trials, log)
        summary["band_limited"] = band_limited_rows(CONDITIONS, trials, log, analyse)
    _figures(out, runs, summary.get("baselines", {}).get("nominal", {}))
    (out / "trends.json").write_text(json.dumps(summary, indent=1))
    (out / "trends.md").write_text(_markdown(summary))
    log(f"wrote {out}/fig15.png .. fig21.png, overlay.png, trends.json, trends.md")
    return summary


Tune = Callable[[dict[str, Any]], tuple[dict[str, float] | None, RunResult | None]]
"""Weights re-tuned for a spec and the run with them, or (None, None) if none was found
(`service.studies.in_process.tune_weights`: the engine does not import the service)."""


def reproduce_rig(
    out: Path,
    *,
    trials: int = 200,
    log: Callable[[str], None] = lambda _: None,
    conditions: Sequence[str] | None = None,
    tune: Tune | None = None,
) -> dict[str, Any]:
    """The seven variants (default weights) under every condition of RIG_CONDITIONS (or the named
    `conditions`); writes trends.json and trends.md to `out`: the four trends of Section 5 per condition, as
    a table trend x condition, and per trend the conditions under which it holds and fails. A run that
    diverges counts with an infinite MSE. With `tune`, every variant also runs under every condition with
    the weights `tune` gives for it, and the trends of those runs are tabled beside (the "tuned" key)."""
    names = list(RIG_CONDITIONS) if conditions is None else list(conditions)
    unknown = [c for c in names if c not in RIG_CONDITIONS]
    if unknown:
        raise EngineError("conditions", f"unknown {unknown}: the conditions are {list(RIG_CONDITIONS)}")
    out.mkdir(parents=True, exist_ok=True)
    runs: dict[str, dict[str, dict[str, Any]]] = {name: {} for name in names}
    tuned: dict[str, dict[str, dict[str, Any]]] = {name: {} for name in names}
    for name in names:
        for variant in VARIANTS:
            spec = {"scheme": variant.scheme.model_dump(), "trials": trials, **RIG_CONDITIONS[name]}
            runs[name][variant.scheme.key] = _rig_row(variant, spec, None, f"{name}: {variant.scheme.key}", log)
            if tune is not None:
                weights, result = tune(spec)
                label = f"{name}: {variant.scheme.key} tuned"
                if weights is None or result is None:
                    tuned[name][variant.scheme.key] = _diverged(
                        variant, _report(spec), trials, "no feasible weights found"
                    )
                    log(f"{label}: no feasible weights found")
                    continue
                tuned[name][variant.scheme.key] = _rig_row(variant, {**spec, "weights": weights}, result, label, log)
    summary: dict[str, Any] = {
        "trials": trials,
        "conditions": {name: RIG_CONDITIONS[name] for name in names},
        "variants": runs,
        "trends": {name: trends(rows) for name, rows in runs.items()},
    }
    if tune is not None:
        summary["tuned"] = {"variants": tuned, "trends": {name: trends(rows) for name, rows in tuned.items()}}
    (out / "trends.json").write_text(json.dumps(summary, indent=1))
    (out / "trends.md").write_text(_rig_markdown(summary))
    log(f"wrote {out}/trends.json, trends.md")
    return summary


def _report(spec: dict[str, Any]) -> dict[str, Any]:
    """The analysis of the spec's design (the three axes share one: the x axis's), once per design."""
    return _analysed(json.dumps({key: spec[key] for key in ("scheme", "trials", "weights") if key in spec}))


@functools.lru_cache(maxsize=64)
def _analysed(design: str) -> dict[str, Any]:
    return analyse({**json.loads(design), "axes": {"x": {}}})["axes"]["x"]


def _rig_row(
    variant: Variant, spec: dict[str, Any], result: RunResult | None, label: str, log: Callable[[str], None]
) -> dict[str, Any]:
    """The row of `spec` (run now unless its `result` is given), with its weights and analysis."""
    report = _report(spec)
    try:
        result = run(spec) if result is None else result
    except SimulationError as exc:
        log(f"{label} diverged ({exc.message})")
        return _diverged(variant, report, spec["trials"], exc.message)
    row = _row(variant, result.mse, result.effort, result.peak, report, result.timings)
    log(f"{label} MSE {result.mse[0]:.2e} -> {result.mse[-1]:.2e}, simulation {result.timings['simulate_s']:.2f} s")
    weights = spec.get("weights", row["weights"])
    return row | {"weights": weights, "saturated_fraction": result.summary().get("saturated_fraction", 0.0)}


def _diverged(variant: Variant, report: dict[str, Any], trials: int, message: str) -> dict[str, Any]:
    """The row of a run that diverged: every error metric infinite."""
    inf = np.full(trials, np.inf)
    return _row(variant, inf, inf, inf, report, {"design_s": 0.0, "simulate_s": 0.0}) | {"diverged": message}


def _row(
    variant: Variant,
    mse: np.ndarray,
    effort: np.ndarray,
    peak: np.ndarray,
    report: dict[str, Any],
    timings: dict[str, float],
) -> dict[str, Any]:
    below = np.flatnonzero(mse <= CONVERGED * mse[0]) if np.isfinite(mse[0]) else np.array([], int)
    slowest = report["slowest_modes"][0]
    return {
        "figure": variant.figure,
        "section": variant.section,
        "title": variant.title,
        "weights": variant.weights.model_dump(),
        "observer": variant.observer.model_dump(),
        "mse": mse.tolist(),
        "mse_at": {str(k): float(mse[k - 1]) for k in (1, 10, 50, len(mse)) if k <= len(mse)},
        "final_mse": float(mse[-1]),
        "mean_effort": float(effort.mean()),
        "max_peak_error": float(peak.max()),
        "largest_rise": _largest_rise(mse),
        "trials_to_converge": int(below[0] + 1) if below.size else None,
        "slowest_mode": {"abs": slowest["abs"], "frequency_hz": slowest["frequency_hz"]},
        "hinf": report["h"]["hinf"],
        "hinf_holds": report["h"]["holds"],
        "lifted": report.get("lifted"),
        "timings": timings,
    }


def _largest_rise(mse: np.ndarray) -> float:
    """Transient growth of an MSE curve: max over k of MSE_k / min_{j<k} MSE_j (1 when monotone)."""
    if not np.all(np.isfinite(mse)):
        return float("inf")
    running_min = np.minimum.accumulate(mse)
    return float(max(1.0, np.max(mse[1:] / running_min[:-1]))) if mse.size > 1 else 1.0


def _pairs(
    rows: dict[str, dict[str, Any]],
    pairs: list[tuple[str, str]],
    metric: Callable[[dict], float],
    better: Callable[[float, float], bool],
) -> tuple[list[dict[str, Any]], bool]:
    evidence: list[dict[str, Any]] = []
    for a, b in pairs:
        va, vb = metric(rows[a]), metric(rows[b])
        evidence.append({"a": a, "b": b, "a_value": va, "b_value": vb, "holds": bool(better(va, vb))})
    return evidence, sum(e["holds"] for e in evidence) > len(evidence) / 2


def trends(rows: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The four conclusions of Section 5, each with the numbers behind it and whether it holds.

    Each is judged pair by pair over variants that differ in that one choice only, and holds when it
    holds for most pairs: (i) final MSE, ILC below RC; (ii) trials to converge (previous fewer) and
    the largest rise of the MSE curve (previous larger); (iii) final MSE, two models below one;
    (iv) mean effort, two models above one.
    """

    def speed(r: dict) -> float:
        return r["trials_to_converge"] or float("inf")

    lower = lambda a, b: a < b  # noqa: E731 - tiny comparison predicates read best inline
    higher = lambda a, b: a > b  # noqa: E731
    same_path = [
        ("ilc-2-current", "rc-2-current"),
        ("ilc-2-previous", "rc-2-previous"),
        ("ilc-1-current", "rc-1-current"),
    ]
    paths = [
        ("ilc-2-previous", "ilc-2-current"),
        ("rc-2-previous", "rc-2-current"),
        ("ilc-1-previous", "ilc-1-current"),
    ]
    models = [
        ("ilc-2-current", "ilc-1-current"),
        ("ilc-2-previous", "ilc-1-previous"),
        ("rc-2-current", "rc-1-current"),
    ]
    out: list[dict[str, Any]] = []
    ev, holds = _pairs(rows, same_path, lambda r: r["final_mse"], lower)
    out.append({"id": "i", "metric": "final MSE (a: ILC, b: RC)", "evidence": ev, "holds": holds})
    ev_fast, fast = _pairs(rows, paths, speed, lower)
    ev_fast = [e | {"infinite": "never reached"} for e in ev_fast]  # inf trials: not a divergence
    ev_tr, larger = _pairs(rows, paths, lambda r: r["largest_rise"], higher)
    out.append(
        {
            "id": "ii",
            "metric": "trials until MSE <= 1e-2 x trial 1, and the largest rise of the MSE "
            "curve, max_k MSE_k / min_(j<k) MSE_j (a: previous, b: current)",
            "evidence": ev_fast + ev_tr,
            "holds": fast and larger,
            "parts": {"converges_faster": fast, "larger_transients": larger},
        }
    )
    ev, holds = _pairs(rows, models, lambda r: r["final_mse"], lower)
    out.append({"id": "iii", "metric": "final MSE (a: two models, b: one)", "evidence": ev, "holds": holds})
    ev, holds = _pairs(rows, models, lambda r: r["mean_effort"], higher)
    out.append({"id": "iv", "metric": "mean effort (a: two models, b: one)", "evidence": ev, "holds": holds})
    for trend in out:
        trend["statement"] = TREND_STATEMENTS[trend["id"]]
    return out


def _figures(out: Path, runs: dict[str, dict[str, dict[str, Any]]], baselines: dict[str, dict[str, Any]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    nominal, lab = runs["nominal"], runs["lab"]
    for key, row in nominal.items():
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=110)
        _plot(ax, row, label="nominal model")
        _plot(ax, lab[key], label="lab: +30 % gain, 10 um noise", style="--")
        ax.legend(fontsize=7)
        ax.set_title(f"Fig. {row['figure']}: {row['title']}", fontsize=9)
        fig.tight_layout()
        fig.savefig(out / f"fig{row['figure']}.png")
        plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=110)
    for row in nominal.values():
        _plot(ax, row, label=f"Fig. {row['figure']}: {row['title']}")
    for family, row in baselines.items():
        _plot(ax, row, label=f"baseline: {family}", style=":")
    ax.legend(fontsize=6 if baselines else 7)
    what = "all seven variants and the classical baselines" if baselines else "all seven variants"
    ax.set_title(f"MSE per trial, {what} (gantry, default weights)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "overlay.png")
    plt.close(fig)


def _plot(ax: Any, row: dict[str, Any], label: str | None = None, style: str = "-") -> None:
    mse = np.asarray(row["mse"])
    ax.semilogy(np.arange(1, mse.size + 1), mse, style, label=label, lw=1.2)
    ax.set_xlabel("trial")
    ax.set_ylabel("MSE (m$^2$)")
    ax.grid(True, which="both", alpha=0.3)


def _markdown(summary: dict[str, Any]) -> str:
    lines = [f"# Reproduction of Figures 15-21 ({summary['trials']} trials, gantry, default weights)", ""]
    for name, extra in summary["conditions"].items():
        lines += [f"## {name} conditions: {json.dumps(extra) if extra else 'the design model, no noise'}", ""]
        lines += [*_variant_table(summary["variants"][name]), ""]
        lines += [f"### The four trends of Section 5, computed ({name})", ""]
        for t in summary["trends"][name]:
            lines += [
                f"#### ({t['id']}) {t['statement']}: {'holds' if t['holds'] else 'does NOT hold'}",
                "",
                f"Metric: {t['metric']}.",
                "",
            ]
            lines += [
                f"- {e['a']} = {e['a_value']:.3e} vs {e['b']} = {e['b_value']:.3e}: "
                f"{'holds' if e['holds'] else 'does not hold'}"
                for e in t["evidence"]
            ]
            lines.append("")
    if "baselines" in summary:
        lines += [*baseline_tables(summary), *band_limited_tables(summary)]
    return "\n".join(lines)


def _variant_table(rows: dict[str, dict[str, Any]]) -> list[str]:
    lines = [
        "| fig | variant | q1 | q2 | r | MSE 1 | MSE 10 | MSE 50 | MSE final | mean effort | slowest mode "
        "| ‖H‖∞ < 1 | design (s) | simulation (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, r in rows.items():
        at, w, mode = r["mse_at"], r["weights"], r["slowest_mode"]
        hinf = "holds" if r["hinf_holds"] else f"does not hold ({r['hinf']:.3f})"
        lines.append(
            f"| {r['figure']} | {key} | {w['q1']:g} | {w['q2']:g} | {w['r']:g} | {at.get('1', 0):.2e} | "
            f"{at.get('10', float('nan')):.2e} | {at.get('50', float('nan')):.2e} | {r['final_mse']:.2e} | "
            f"{r['mean_effort']:.3f} | abs {mode['abs']:.7f} at {mode['frequency_hz']:.1f} Hz | {hinf} | "
            f"{r['timings']['design_s']:.2f} | {r['timings']['simulate_s']:.2f} |"
        )
    return lines


def _cell(trend: dict[str, Any]) -> str:
    """holds / does NOT hold, and per pair a / b of the trend's metric (for (ii): trials and rises)."""
    ratios = ", ".join(_ratio(e["a_value"], e["b_value"], e.get("infinite", "diverged")) for e in trend["evidence"])
    return f"{'holds' if trend['holds'] else 'does NOT hold'} ({ratios})"


def _ratio(a: float, b: float, infinite: str = "diverged") -> str:
    """a / b to two digits, or which of them is infinite (`infinite` says what that means)."""
    if np.isinf(a) or np.isinf(b):
        return infinite if np.isinf(a) and np.isinf(b) else (f"a {infinite}" if np.isinf(a) else f"b {infinite}")
    return f"{a / b:.2g}" if b else "inf"


def _rig_markdown(summary: dict[str, Any]) -> str:
    conditions = list(summary["conditions"])
    tuned = summary.get("tuned")
    ids = [t["id"] for t in summary["trends"][conditions[0]]]

    def trend(trends: dict[str, list[dict[str, Any]]], c: str, t: str) -> dict[str, Any]:
        return next(x for x in trends[c] if x["id"] == t)

    lines = [
        f"# The four trends of Section 5 under each rig effect ({summary['trials']} trials, gantry)",
        "",
        "Each effect alone at its default magnitude on the design model (no gain error, no noise), all of them, "
        "and all of them in lab conditions (30 % gain, 10 um noise). Weights are the defaults of docs/weights.md"
        + (
            "; a row 'tuned' has q1 and q2 re-tuned for that condition and variant (the runs' tables below)"
            if tuned
            else ", not re-tuned per condition"
        )
        + ". A cell: holds / does NOT hold, then per pair the ratio a / b of the trend's "
        "metric (i: final MSE ILC / RC; ii: trials to converge previous / current for three pairs, then the "
        "largest MSE rise previous / current for three pairs; iii: final MSE two / one models; iv: mean effort "
        "two / one models).",
        "",
        "| condition | " + " | ".join(f"({t}) {TREND_STATEMENTS[t]}" for t in ids) + " |",
        "|---|" + "---|" * len(ids),
    ]
    for c in conditions:
        lines.append(f"| {c} | " + " | ".join(_cell(trend(summary["trends"], c, t)) for t in ids) + " |")
        if tuned:
            lines.append(f"| {c}, tuned | " + " | ".join(_cell(trend(tuned["trends"], c, t)) for t in ids) + " |")
    lines.append("")
    for t in ids:
        cells = {c: trend(summary["trends"], c, t) for c in conditions}
        held = [c for c in conditions if cells[c]["holds"]]
        failed = [c for c in conditions if not cells[c]["holds"]]
        lines += [
            f"## ({t}) {TREND_STATEMENTS[t]}",
            "",
            f"Holds under: {', '.join(held) or 'none of them'}. Does not hold under: {', '.join(failed) or 'none'}.",
        ]
        if "none" in cells:
            flips = [c for c in conditions if c != "none" and cells[c]["holds"] != cells["none"]["holds"]]
            lines[-1] += f" Without any effect it {'holds' if cells['none']['holds'] else 'does not hold'}; " + (
                f"the effects that change that: {', '.join(flips)}." if flips else "no effect alone changes that."
            )
        if tuned:
            changed = [c for c in conditions if trend(tuned["trends"], c, t)["holds"] != cells[c]["holds"]]
            lines[-1] += " With re-tuned weights " + (
                f"the verdict changes under: {', '.join(changed)}." if changed else "no verdict changes."
            )
        lines.append("")
    lines += ["## The runs", ""]
    for c in conditions:
        lines += [f"### {c}: {json.dumps(summary['conditions'][c]) if summary['conditions'][c] else 'no effect'}", ""]
        lines += [*_variant_table(summary["variants"][c]), ""]
        if tuned:
            lines += [f"#### {c}, weights re-tuned", "", *_variant_table(tuned["variants"][c]), ""]
    return "\n".join(lines)
