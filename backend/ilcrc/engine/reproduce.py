"""`ilcrc reproduce`: the seven variants of Figures 15-21 on the gantry, their figures, and the four
trends of Section 5 computed from the runs (not asserted): whether each holds in simulation."""

from __future__ import annotations

import importlib.util
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import analyse
from .defaults import LAB_CONDITIONS, VARIANTS, Variant
from .errors import EngineError, SimulationError
from .rig.spec import EFFECTS
from .run import run

__all__ = ["RIG_CONDITIONS", "reproduce", "reproduce_rig", "trends"]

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
(`rig.spec`), all of them, and all of them in lab conditions too."""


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
        from .baselines.reproduce import band_limited_rows, baseline_rows

        summary["baselines"] = baseline_rows(CONDITIONS, trials, log)
        summary["band_limited"] = band_limited_rows(CONDITIONS, trials, log, analyse)
    _figures(out, runs, summary.get("baselines", {}).get("nominal", {}))
    (out / "trends.json").write_text(json.dumps(summary, indent=1))
    (out / "trends.md").write_text(_markdown(summary))
    log(f"wrote {out}/fig15.png .. fig21.png, overlay.png, trends.json, trends.md")
    return summary


def reproduce_rig(out: Path, *, trials: int = 200, log: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    """The seven variants (default weights) under every condition of RIG_CONDITIONS; writes trends.json and
    trends.md to `out`: the four trends of Section 5 per condition, as a table trend x condition, and per
    trend the conditions under which it holds and fails. A run that diverges counts with an infinite MSE."""
    out.mkdir(parents=True, exist_ok=True)
    reports = {
        v.scheme.key: analyse({"scheme": v.scheme.model_dump(), "trials": trials, "axes": {"x": {}}})["axes"]["x"]
        for v in VARIANTS
    }
    runs: dict[str, dict[str, dict[str, Any]]] = {}
    for name, extra in RIG_CONDITIONS.items():
        runs[name] = {}
        for variant in VARIANTS:
            key = variant.scheme.key
            try:
                result = run({"scheme": variant.scheme.model_dump(), "trials": trials, **extra})
            except SimulationError as exc:
                runs[name][key] = _diverged(variant, reports[key], trials, exc.message)
                log(f"{name}: {key} diverged ({exc.message})")
                continue
            row = _row(variant, result.mse, result.effort, result.peak, reports[key], result.timings)
            runs[name][key] = row | {"saturated_fraction": result.summary().get("saturated_fraction", 0.0)}
            log(
                f"{name}: {key} MSE {result.mse[0]:.2e} -> {result.mse[-1]:.2e}, "
                f"simulation {result.timings['simulate_s']:.2f} s"
            )
    summary = {
        "trials": trials,
        "conditions": RIG_CONDITIONS,
        "variants": runs,
        "trends": {name: trends(rows) for name, rows in runs.items()},
    }
    (out / "trends.json").write_text(json.dumps(summary, indent=1))
    (out / "trends.md").write_text(_rig_markdown(summary))
    log(f"wrote {out}/trends.json, trends.md")
    return summary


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
        from .baselines.tables import band_limited_tables, baseline_tables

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
    ratios = ", ".join(_ratio(e["a_value"], e["b_value"]) for e in trend["evidence"])
    return f"{'holds' if trend['holds'] else 'does NOT hold'} ({ratios})"


def _ratio(a: float, b: float) -> str:
    if np.isinf(a) or np.isinf(b):
        return "diverged" if np.isinf(a) and np.isinf(b) else ("a diverged" if np.isinf(a) else "b diverged")
    return f"{a / b:.2g}" if b else "inf"


def _rig_markdown(summary: dict[str, Any]) -> str:
    conditions = list(summary["conditions"])
    by_trend = {
        t["id"]: {c: next(x for x in summary["trends"][c] if x["id"] == t["id"]) for c in conditions}
        for t in summary["trends"]["none"]
    }
    lines = [
        f"# The four trends of Section 5 under each rig effect ({summary['trials']} trials, gantry, default weights)",
        "",
        "Each effect alone at its default magnitude on the design model (no gain error, no noise), all of them, "
        "and all of them in lab conditions (30 % gain, 10 um noise). Weights are the defaults of docs/weights.md, "
        "not re-tuned per condition. A cell: holds / does NOT hold, then per pair the ratio a / b of the trend's "
        "metric (i: final MSE ILC / RC; ii: trials to converge previous / current for three pairs, then the "
        "largest MSE rise previous / current for three pairs; iii: final MSE two / one models; iv: mean effort "
        "two / one models).",
        "",
        "| condition | " + " | ".join(f"({t}) {TREND_STATEMENTS[t]}" for t in by_trend) + " |",
        "|---|" + "---|" * len(by_trend),
    ]
    for c in conditions:
        lines.append(f"| {c} | " + " | ".join(_cell(by_trend[t][c]) for t in by_trend) + " |")
    lines.append("")
    for t, cells in by_trend.items():
        held = [c for c in conditions if cells[c]["holds"]]
        failed = [c for c in conditions if not cells[c]["holds"]]
        flips = [c for c in conditions if c != "none" and cells[c]["holds"] != cells["none"]["holds"]]
        lines += [
            f"## ({t}) {TREND_STATEMENTS[t]}",
            "",
            f"Holds under: {', '.join(held) or 'none of them'}. Does not hold under: {', '.join(failed) or 'none'}. "
            f"Without any effect it {'holds' if cells['none']['holds'] else 'does not hold'}; "
            + (f"the effects that change that: {', '.join(flips)}." if flips else "no effect alone changes that."),
            "",
        ]
    lines += ["## The runs", ""]
    for c in conditions:
        lines += [f"### {c}: {json.dumps(summary['conditions'][c]) if summary['conditions'][c] else 'no effect'}", ""]
        lines += [*_variant_table(summary["variants"][c]), ""]
    return "\n".join(lines)
