"""The four trends of Section 5, judged pair by pair by metrics that can resolve them (issue 27).

Each trend compares pairs of variants that differ in one choice only, on one metric, and a pair's difference
counts only beyond that metric's resolution; inside it the pair reads "no difference", not holds or fails:

    (i), (iii)  final MSE             resolution: the runs' own scatter, RESOLVE x the residual SD of ln MSE over
                                      their last TAIL trials about their trend, the two combined in quadrature
    (ii)        fitted per-trial rate rho of ln MSE_k = a + k ln rho over trials 2-10 (RATE_TRIALS): resolution
                                      RESOLVE x the fits' standard errors combined; trials to 1 % of trial 1 is
                                      reported beside it (resolution one trial) but does not decide, because it
                                      counts trial 1, where previous-error feedforward (D_w = 0) cannot act yet
                and the largest rise  max_k MSE_k / min_(j<k) MSE_j, resolution as for the final MSE
    (iv)        mean effort, the input on the samples no error sees taken as 0 (`AxisResult.seen_effort`):
                                      resolution the largest distance of any variant's last-trial effort from the
                                      exact tracker's (the floor, `effort_floor`), which all of them approach

A trend holds when it holds for most pairs, fails when it fails for most, reads "no difference" when most pairs
are inside their resolution, and "mixed" otherwise; (ii) holds when both its parts do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .lifted import lifted_plant, relative_degree
from .run import prepare

__all__ = [
    "HOW_JUDGED",
    "RATE_TRIALS",
    "RESOLVE",
    "TAIL",
    "TREND_STATEMENTS",
    "VERDICTS",
    "effort_floor",
    "fitted_rate",
    "tail_scatter",
    "trends",
]

TREND_STATEMENTS = {
    "i": "ILC attains lower error than RC (resetting between trials)",
    "ii": "previous-error feedforward converges faster, with larger transients, than current-error feedback",
    "iii": "two internal models lead to slightly lower error than one",
    "iv": "two internal models need more control effort than one",
}
RATE_TRIALS = (2, 10)
"""The trials (1-based, inclusive) over which the per-trial rate of ln MSE is fitted."""
TAIL = 10
"""The last trials whose scatter about their own linear trend (in ln MSE) sets a run's resolution of its MSE."""
RESOLVE = 2.0
"""A pair differs when its gap exceeds this many standard deviations of the two metrics combined."""

Verdict = str
""""holds", "does not hold", "no difference" (or, for a trend, "mixed")."""
VERDICTS = ("holds", "does not hold", "no difference", "mixed")

HOW_JUDGED = [
    "How each verdict is judged. Each trend compares pairs of variants that differ in that one choice only, on "
    "one metric, and a pair differs only beyond that metric's resolution (inside it: no difference). A trend "
    "holds (fails) when most of its pairs hold (fail), reads no difference when most are inside their "
    "resolution, and mixed otherwise.",
    "",
    f"- (i) and (iii): the final MSE. Resolution: the runs' own scatter, {RESOLVE:g} x the residual SD of ln MSE over "
    f"their last {TAIL} trials about their trend, the two runs' combined; with measurement noise the last trial's "
    "MSE is one sample of it, and a gap inside it would change with the seed.",
    "- (ii) converges faster: the per-trial rate fitted to ln MSE over trials 2-10 (smaller is faster), resolution "
    f"{RESOLVE:g} x the two fits' standard errors combined. Trials to 1 % of trial 1 is given beside it (resolution "
    "one trial) but does not decide: it counts trial 1, in which previous-error feedforward (D_w = 0) cannot act "
    "yet, so it charges that path a one-trial lag of its structure, not of its learning. (ii) larger transients: "
    "the largest rise of the MSE curve, max_k MSE_k / min_(j<k) MSE_j, resolved like the final MSE. (ii) holds when "
    "both parts do.",
    "- (iv): the mean effort over the trials with the input on the samples no error of a trial sees (ILC: the last; "
    "nothing corrects it, it drifts) taken as 0, as the exact tracking input (the floor) has it. Every variant's "
    "input approaches the floor's as it learns, so what they need is the same to within how far the last trial "
    "still is from the floor: that largest distance over the variants is the resolution.",
]
"""The paragraph trends.md gives before its tables (`reproduce` and `reproduce_rig`)."""


def fitted_rate(mse: np.ndarray) -> dict[str, float]:
    """rho of ln MSE_k = a + k ln rho over RATE_TRIALS (the per-trial factor; below 1 it converges) and the
    standard error of ln rho; inf for a curve that is not finite there, nan when it has too few trials."""
    first, last = RATE_TRIALS
    k = np.arange(first, min(last, mse.size) + 1)
    if k.size < 3:
        return {"rate": float("nan"), "ln_se": float("nan")}
    values = mse[k - 1]
    if not np.all(np.isfinite(values) & (values > 0)):
        return {"rate": float("inf"), "ln_se": 0.0}
    slope, se = _line(k, np.log(values))
    return {"rate": float(np.exp(slope)), "ln_se": se}


def tail_scatter(mse: np.ndarray) -> float:
    """The residual standard deviation of ln MSE over the last TAIL trials about their fitted line (0 for a curve
    too short to have one, inf for one that is not finite there)."""
    values = mse[-TAIL:]
    if values.size < 4:
        return 0.0
    if not np.all(np.isfinite(values) & (values > 0)):
        return float("inf")
    k = np.arange(values.size, dtype=float)
    y = np.log(values)
    design = np.vstack([np.ones_like(k), k]).T
    residual = y - design @ np.linalg.lstsq(design, y, rcond=None)[0]
    return float(np.sqrt(residual @ residual / (values.size - 2)))


def _line(k: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Slope of the least-squares line through (k, y) and its standard error."""
    design = np.vstack([np.ones_like(k, dtype=float), k]).T
    coef = np.linalg.lstsq(design, y, rcond=None)[0]
    residual = y - design @ coef
    variance = residual @ residual / (k.size - 2)
    return float(coef[1]), float(np.sqrt(variance * np.linalg.inv(design.T @ design)[1, 1]))


def effort_floor(spec: dict[str, Any]) -> float:
    """The effort of exact tracking, the mean of u*^2 over every axis's samples and inputs, where u* solves
    G_r u* = r(d..N-1) on the simulated (true) plant from rest (least squares) and is 0 on the last d samples,
    which no error sees. Every variant's input approaches it as it learns; the rig's delay and resonance are not
    in it."""
    total, count = 0.0, 0
    for problem in prepare(spec).axes:
        plant, n = problem.true_plant, problem.n_samples
        d = relative_degree(plant, n)
        g_r = lifted_plant(plant, n)[d * plant.m :, : (n - d) * plant.p]
        u = np.linalg.lstsq(g_r, problem.reference[d:].reshape(-1), rcond=None)[0]
        total += float(u @ u)
        count += n * plant.p
    return total / count


def _pairs(
    rows: dict[str, dict[str, Any]],
    pairs: list[tuple[str, str]],
    metric: Callable[[dict[str, Any]], float],
    better: Callable[[float, float], bool],
    resolved: Callable[[dict[str, Any], dict[str, Any]], bool],
) -> list[dict[str, Any]]:
    """Per pair its values and verdict: "no difference" unless `resolved`, else holds by `better`."""
    evidence = []
    for a, b in pairs:
        va, vb = metric(rows[a]), metric(rows[b])
        verdict = "no difference" if not resolved(rows[a], rows[b]) else "holds" if better(va, vb) else "does not hold"
        evidence.append({"a": a, "b": b, "a_value": va, "b_value": vb, "verdict": verdict, "holds": verdict == "holds"})
    return evidence


def _overall(evidence: list[dict[str, Any]]) -> Verdict:
    """The verdict most pairs give, "mixed" when none has a majority."""
    for verdict in ("holds", "does not hold", "no difference"):
        if sum(e["verdict"] == verdict for e in evidence) > len(evidence) / 2:
            return verdict
    return "mixed"


def _both(first: Verdict, second: Verdict) -> Verdict:
    """The verdict of "A and B": fails if either fails, holds if both hold."""
    if "does not hold" in (first, second):
        return "does not hold"
    if first == second:
        return first
    return "no difference" if "no difference" in (first, second) else "mixed"


def _log_gap(
    sigma: Callable[[dict[str, Any]], float], value: Callable[[dict[str, Any]], float]
) -> Callable[[dict[str, Any], dict[str, Any]], bool]:
    """`resolved` for a positive metric whose uncertainty in ln is `sigma`: |ln a - ln b| beyond RESOLVE sigmas
    combined (an infinite value, a diverged run, differs from a finite one and not from another infinite)."""

    def resolved(ra: dict[str, Any], rb: dict[str, Any]) -> bool:
        a, b = value(ra), value(rb)
        if np.isinf(a) or np.isinf(b):
            return bool(np.isinf(a) != np.isinf(b))
        return bool(abs(np.log(a) - np.log(b)) > RESOLVE * np.hypot(sigma(ra), sigma(rb)))

    return resolved


def trends(rows: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The four conclusions of Section 5, each with the numbers behind it, its metric and resolution and its
    verdict ("verdict"; "holds" is whether it holds). The rows are `reproduce`'s."""

    def lower(a: float, b: float) -> bool:
        return a < b

    def higher(a: float, b: float) -> bool:
        return a > b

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
    scatter = _log_gap(lambda r: r["tail_scatter"], lambda r: r["final_mse"])
    final = "final MSE, lower is better, resolved beyond the runs' own scatter over their last trials"
    out: list[dict[str, Any]] = [
        {"id": "i", "metric": f"{final} (a: ILC, b: RC)", "evidence": _pairs(rows, same_path, _final, lower, scatter)}
    ]

    rate = _pairs(rows, paths, _rate, lower, _log_gap(lambda r: r["rate_2_10"]["ln_se"], _rate))
    trials = _pairs(rows, paths, _trials, lower, lambda ra, rb: abs(_trials(ra) - _trials(rb)) > 1)
    rises = _pairs(rows, paths, _rise, higher, _log_gap(lambda r: r["tail_scatter"], _rise))
    parts = {"converges_faster": _overall(rate), "larger_transients": _overall(rises)}
    out.append(
        {
            "id": "ii",
            "metric": "the per-trial rate of MSE fitted over trials 2-10 (smaller is faster; it decides), trials to "
            "1 % of trial 1 (reported: it counts trial 1, where previous-error feedforward cannot act yet), and "
            "the largest rise of the MSE curve, max_k MSE_k / min_(j<k) MSE_j (a: previous, b: current)",
            "evidence": [e | {"part": "rate"} for e in rate]
            + [e | {"part": "trials to 1 %", "infinite": "never reached"} for e in trials]
            + [e | {"part": "largest rise"} for e in rises],
            "parts": parts | {"converges_faster_in_trials": _overall(trials)},
            "verdict": _both(parts["converges_faster"], parts["larger_transients"]),
        }
    )
    out.append(
        {
            "id": "iii",
            "metric": f"{final} (a: two models, b: one)",
            "evidence": _pairs(rows, models, _final, lower, scatter),
        }
    )
    floor = next(iter(rows.values()))["effort_floor"]
    spread = max(abs(r["final_seen_effort"] / floor - 1.0) for r in rows.values())
    out.append(
        {
            "id": "iv",
            "metric": f"mean effort without the input no error sees, against the exact tracker's {floor:.4g}; resolved "
            f"beyond {100 * spread:.2g} % of it, as far as any variant's last trial still is from it (a: two "
            "models, b: one)",
            "evidence": _pairs(
                rows,
                models,
                lambda r: r["mean_seen_effort"],
                higher,
                lambda ra, rb: abs(ra["mean_seen_effort"] - rb["mean_seen_effort"]) > spread * floor,
            ),
            "resolution": spread,
        }
    )
    for trend in out:
        trend.setdefault("verdict", _overall(trend["evidence"]))
        trend["holds"] = trend["verdict"] == "holds"
        trend["statement"] = TREND_STATEMENTS[trend["id"]]
    return out


def _final(r: dict[str, Any]) -> float:
    return float(r["final_mse"])


def _rate(r: dict[str, Any]) -> float:
    return float(r["rate_2_10"]["rate"])


def _trials(r: dict[str, Any]) -> float:
    return float(r["trials_to_converge"] or float("inf"))


def _rise(r: dict[str, Any]) -> float:
    return float(r["largest_rise"])
