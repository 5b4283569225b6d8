"""The trend verdicts of Section 5 (`engine.trends`): metrics that can resolve what they judge (issue 27)."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import run
from ilcrc.engine.trends import effort_floor, fitted_rate, tail_scatter, trends


def test_the_fitted_rate_of_a_geometric_curve_is_its_factor_and_its_tail_scatter_is_its_noise() -> None:
    k = np.arange(1, 201)
    mse = 3e-3 * 0.6 ** (k - 1)
    fit = fitted_rate(mse)
    assert fit["rate"] == pytest.approx(0.6, rel=1e-12) and fit["ln_se"] < 1e-12
    noisy = 1e-10 * np.exp(0.05 * np.random.default_rng(0).standard_normal(200))
    assert 0.02 < tail_scatter(noisy) < 0.1 and tail_scatter(mse) < 1e-12


def test_the_floor_is_the_exact_tracking_input_s_effort_on_the_simulated_plant() -> None:
    """3.561 on the gantry's three axes (the value issue 27 measured); a true plant of gain 1.3 needs 1/1.3^2 of it."""
    assert effort_floor({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}) == pytest.approx(
        3.561, abs=5e-4
    )
    lab = effort_floor({"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "true_plant": {"gain": 1.3}})
    assert lab == pytest.approx(3.561 / 1.69, abs=5e-4)


def _row(mse: np.ndarray, *, effort: float = 3.5, final_effort: float = 3.561) -> dict:
    below = np.flatnonzero(mse <= 1e-2 * mse[0])
    running = np.minimum.accumulate(mse)
    return {
        "final_mse": float(mse[-1]),
        "tail_scatter": tail_scatter(mse),
        "rate_2_10": fitted_rate(mse),
        "trials_to_converge": int(below[0] + 1) if below.size else None,
        "largest_rise": float(max(1.0, np.max(mse[1:] / running[:-1]))),
        "mean_seen_effort": effort,
        "final_seen_effort": final_effort,
        "effort_floor": 3.561,
    }


def test_a_gap_inside_the_metric_s_resolution_reads_no_difference() -> None:
    """Previous-error feedforward one trial late (it cannot act in trial 1) but faster per trial: trials to 1 % calls
    it a tie, the fitted rate resolves it; final MSEs 1 % apart under 5 % noise are no difference; efforts 1 % apart
    when the last trials are 2 % from the floor are no difference, 10 % apart they differ."""
    k = np.arange(1, 201)
    noise = np.exp(0.05 * np.random.default_rng(1).standard_normal(200))
    current = np.maximum(3e-3 * 0.62 ** (k - 1), 1e-10) * noise
    previous = np.r_[3e-3, np.maximum(3e-3 * 0.55 ** (k[:-1] - 1), 1.01e-10)] * noise
    rows = {}
    for models, effort in ((2, 3.3), (1, 3.0)):
        rows[f"ilc-{models}-current"] = _row(current, effort=effort)
        rows[f"ilc-{models}-previous"] = _row(previous, effort=effort * 1.01)
        rows[f"rc-{models}-current"] = _row(current * 2, effort=effort)
        rows[f"rc-{models}-previous"] = _row(previous * 2, effort=effort)
    rows["rc-1-current"]["final_seen_effort"] = 3.561 * 1.02
    verdicts = {t["id"]: t for t in trends(rows)}
    speed = {e["part"]: e for e in verdicts["ii"]["evidence"] if e["a"] == "ilc-2-previous"}
    assert speed["trials to 1 %"]["verdict"] == "no difference" and speed["rate"]["verdict"] == "holds"
    assert verdicts["ii"]["parts"]["converges_faster"] == "holds"
    assert all(e["verdict"] == "no difference" for e in verdicts["iii"]["evidence"][:2])  # same curve, same noise
    assert verdicts["i"]["verdict"] == "holds"  # RC's MSE is twice ILC's: far beyond a 5 % scatter
    effort = {e["a"]: e["verdict"] for e in verdicts["iv"]["evidence"]}
    assert effort == {"ilc-2-current": "holds", "ilc-2-previous": "holds", "rc-2-current": "holds"}
    assert verdicts["iv"]["resolution"] == pytest.approx(0.02)


def test_ilc_s_input_on_the_sample_no_error_sees_drifts_and_is_reported() -> None:
    """The gantry's relative degree is 1: the last sample's input reaches no error of its trial; ILC's drifts to
    several volts on axis y (nothing corrects it), RC's next period sees it."""
    ilc = run({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "axes": {"y": {}}, "trials": 100})
    rc = run({"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "axes": {"y": {}}, "trials": 5})
    axis = ilc.axes["y"]
    assert axis.unseen == 1 and rc.axes["y"].unseen == 0
    assert abs(axis.unseen_input[-1, 0, 0]) > 1.5 * np.abs(axis.u[-1, :-1, 0]).max()
    np.testing.assert_allclose(axis.seen_effort, np.mean(axis.u[:, :-1, 0] ** 2, axis=1) * 199 / 200, rtol=1e-13)
    np.testing.assert_array_equal(rc.seen_effort, rc.effort)
