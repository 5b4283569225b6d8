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
from .rig.effects import EFFECTS, Saturation
from .run import run
from .trends import HOW_JUDGED, TREND_STATEMENTS, VERDICTS, effort_floor, fitted_rate, tail_scatter, trends

__all__ = ["RIG_CONDITIONS", "Tune", "reproduce", "reproduce_rig", "trends"]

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
    floors = {
        name: effort_floor({"scheme": VARIANTS[0].scheme.model_dump(), **extra}) for name, extra in CONDITIONS.items()
    }
    for variant in VARIANTS:
        spec = {"scheme": variant.scheme.model_dump(), "trials": trials}
        report = analyse({**spec, "axes": {"x": {}}})["axes"]["x"]  # the three axes share one design
        for name, extra in CONDITIONS.items():
            result = run({**spec, **extra})
            runs[name][variant.scheme.key] = _row(variant, result, report, floors[name], trials)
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
                        variant, _report(spec), effort_floor(spec), trials, "no feasible weights found"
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
    report, floor = _report(spec), effort_floor(spec)
    try:
        result = run(spec) if result is None else result
    except SimulationError as exc:
        log(f"{label} diverged ({exc.message})")
        return _diverged(variant, report, floor, spec["trials"], exc.message)
    row = _row(variant, result, report, floor, spec["trials"])
    log(f"{label} MSE {result.mse[0]:.2e} -> {result.mse[-1]:.2e}, simulation {result.timings['simulate_s']:.2f} s")
    weights = spec.get("weights", row["weights"])
    return row | {"weights": weights, "saturated_fraction": result.summary().get("saturated_fraction", 0.0)}


def _diverged(variant: Variant, report: dict[str, Any], floor: float, trials: int, message: str) -> dict[str, Any]:
    """The row of a run that diverged: every error metric infinite."""
    return _row(variant, None, report, floor, trials) | {"diverged": message}


def _row(
    variant: Variant, result: RunResult | None, report: dict[str, Any], floor: float, trials: int
) -> dict[str, Any]:
    """A variant's row: the metrics of its curves (all infinite for a run that diverged, `result` None), its
    design's analysis, and its effort beside the exact tracker's `floor` (`trends` says which metric judges what)."""
    inf = np.full(trials, np.inf)
    mse, effort, seen, peak = (
        (inf,) * 4 if result is None else (result.mse, result.effort, result.seen_effort, result.peak)
    )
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
        "tail_scatter": tail_scatter(mse),
        "mean_effort": float(effort.mean()),
        "mean_seen_effort": float(seen.mean()),
        "final_seen_effort": float(seen[-1]),
        "effort_floor": floor,
        "unseen_input": {} if result is None else _unseen(result),
        "max_peak_error": float(peak.max()),
        "largest_rise": _largest_rise(mse),
        "trials_to_converge": int(below[0] + 1) if below.size else None,
        "rate_2_10": fitted_rate(mse),
        "slowest_mode": {"abs": slowest["abs"], "frequency_hz": slowest["frequency_hz"]},
        "hinf": report["h"]["hinf"],
        "hinf_holds": report["h"]["holds"],
        "lifted": report.get("lifted"),
        "timings": {"design_s": 0.0, "simulate_s": 0.0} if result is None else result.timings,
    }


def _unseen(result: RunResult) -> dict[str, dict[str, float]]:
    """Per ILC axis, the last trial's largest |u| on the samples no error sees and on the others (the drift of
    docs/design.md section 4.3, against the rig's saturation limit)."""
    return {
        name: {
            "samples": axis.unseen,
            "last_trial": float(np.max(np.abs(axis.unseen_input[-1]))),
            "elsewhere": float(np.max(np.abs(axis.u[-1, : axis.u.shape[1] - axis.unseen]))),
        }
        for name, axis in result.axes.items()
        if axis.unseen
    }


def _largest_rise(mse: np.ndarray) -> float:
    """Transient growth of an MSE curve: max over k of MSE_k / min_{j<k} MSE_j (1 when monotone)."""
    if not np.all(np.isfinite(mse)):
        return float("inf")
    running_min = np.minimum.accumulate(mse)
    return float(max(1.0, np.max(mse[1:] / running_min[:-1]))) if mse.size > 1 else 1.0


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
    lines += [*HOW_JUDGED, ""]
    for name, extra in summary["conditions"].items():
        lines += [f"## {name} conditions: {json.dumps(extra) if extra else 'the design model, no noise'}", ""]
        lines += [*_variant_table(summary["variants"][name]), "", *_effort_note(summary["variants"][name]), ""]
        lines += [f"### The four trends of Section 5, computed ({name})", ""]
        for t in summary["trends"][name]:
            lines += [f"#### ({t['id']}) {t['statement']}: {_verdict(t['verdict'])}", "", f"Metric: {t['metric']}.", ""]
            if "parts" in t:
                lines += [", ".join(f"{part.replace('_', ' ')}: {v}" for part, v in t["parts"].items()) + ".", ""]
            lines += [
                f"- {e.get('part', '') + ': ' if 'part' in e else ''}{e['a']} = {e['a_value']:.4g} vs "
                f"{e['b']} = {e['b_value']:.4g}: {e['verdict']}"
                for e in t["evidence"]
            ]
            lines.append("")
    if "baselines" in summary:
        lines += [*baseline_tables(summary), *band_limited_tables(summary)]
    return "\n".join(lines)


def _verdict(verdict: str) -> str:
    """A trend's verdict as its heading writes it."""
    return "does NOT hold" if verdict == "does not hold" else verdict


def _variant_table(rows: dict[str, dict[str, Any]]) -> list[str]:
    lines = [
        "| fig | variant | q1 | q2 | r | MSE 1 | MSE 10 | MSE 50 | MSE final | trials to 1 % | rate 2-10 "
        "| mean effort (all / unseen 0) | last trial / floor | slowest mode | ‖H‖∞ < 1 | design (s) | simulation (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, r in rows.items():
        at, w, mode, rate = r["mse_at"], r["weights"], r["slowest_mode"], r["rate_2_10"]
        hinf = "holds" if r["hinf_holds"] else f"does not hold ({r['hinf']:.3f})"
        lines.append(
            f"| {r['figure']} | {key} | {w['q1']:g} | {w['q2']:g} | {w['r']:g} | {at.get('1', 0):.2e} | "
            f"{at.get('10', float('nan')):.2e} | {at.get('50', float('nan')):.2e} | {r['final_mse']:.2e} | "
            f"{r['trials_to_converge'] or 'never'} | {rate['rate']:.3f} ± {rate['rate'] * rate['ln_se']:.3f} | "
            f"{r['mean_effort']:.3f} / {r['mean_seen_effort']:.3f} | "
            f"{r['final_seen_effort'] / r['effort_floor']:.4f} | "
            f"abs {mode['abs']:.7f} at {mode['frequency_hz']:.1f} Hz | {hinf} | "
            f"{r['timings']['design_s']:.2f} | {r['timings']['simulate_s']:.2f} |"
        )
    return lines


def _effort_note(rows: dict[str, dict[str, Any]]) -> list[str]:
    """The floor and ILC's drift on the samples no error sees, against the rig's saturation limit."""
    floor = next(iter(rows.values()))["effort_floor"]
    drift = {
        key: ", ".join(f"{axis} {u['last_trial']:.2f}" for axis, u in r["unseen_input"].items())
        for key, r in rows.items()
        if r["unseen_input"]
    }
    elsewhere = max((u["elsewhere"] for r in rows.values() for u in r["unseen_input"].values()), default=0.0)
    lines = [
        f"Effort: the exact tracking input (the floor) has mean u² = {floor:.4g}; 'unseen 0' takes the input on the "
        "samples no error of a trial sees (ILC: the last one) as 0, as the floor has it; 'last trial / floor' is the "
        "last trial's effort so measured over the floor's."
    ]
    if drift:
        lines[-1] += (
            " ILC's input on that last sample in the last trial (|u|, per axis): "
            + "; ".join(f"{key} {text}" for key, text in drift.items())
            + f", against a peak |u| of {elsewhere:.2f} on the other samples and the rig's ±{Saturation().limit:g} "
            "saturation (docs/design.md, section 4.3)."
        )
    return lines


def _cell(trend: dict[str, Any]) -> str:
    """The verdict, and per pair a / b of the trend's metric (for (ii): rates, trials and rises)."""
    ratios = ", ".join(_ratio(e["a_value"], e["b_value"], e.get("infinite", "diverged")) for e in trend["evidence"])
    return f"{_verdict(trend['verdict'])} ({ratios})"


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
        + ". A cell: the verdict (holds / does NOT hold / no difference / mixed), then per pair the ratio a / b of "
        "the trend's metric (i: final MSE ILC / RC; ii: the fitted rate previous / current for three pairs, trials "
        "to 1 % for three, then the largest MSE rise for three; iii: final MSE two / one models; iv: mean effort "
        "without the unseen samples, two / one models).",
        "",
        *HOW_JUDGED,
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
        under = {v: [c for c in conditions if cells[c]["verdict"] == v] for v in VERDICTS}
        lines += [
            f"## ({t}) {TREND_STATEMENTS[t]}",
            "",
            " ".join(f"{v.capitalize()} under: {', '.join(under[v])}." for v in VERDICTS if under[v]),
        ]
        if "none" in cells:
            flips = [c for c in conditions if c != "none" and cells[c]["verdict"] != cells["none"]["verdict"]]
            lines[-1] += f" Without any effect: {cells['none']['verdict']}; " + (
                f"the effects that change that: {', '.join(flips)}." if flips else "no effect alone changes that."
            )
        if tuned:
            changed = [c for c in conditions if trend(tuned["trends"], c, t)["verdict"] != cells[c]["verdict"]]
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
