"""POST /api/designs/preview against a real service: the launch panel's prediction before a run.

The oracle for the w_minus rule is the textbook quadratic root written out here and the poles that
`POST /api/designs` (a different route, its own pool) reports; the predicted MSE is checked against the
run the same spec then produces.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import httpx
import numpy as np

from tests.support.api import CLIENT_HEADERS, wait_status
from tests.support.live_server import LiveService

N = 200  # the gantry's samples per trial at 100 Hz


def _spec(mode: str, models: int, error_path: str, q1: float, **extra: object) -> dict:
    return {
        "scheme": {"mode": mode, "models": models, "error_path": error_path},
        "weights": {"q1": q1, "q2": 0.01, "r": 1.0},
        "axes": {"x": {}},
        **extra,
    }


def _post(service: LiveService, path: str, spec: dict) -> httpx.Response:
    return httpx.post(f"{service.url}/api{path}", json={"spec": spec}, headers=CLIENT_HEADERS, timeout=300)


def _root(q1: float, r: float) -> float:
    """w_minus = ((2 + c) - sqrt((2 + c)^2 - 4)) / 2, c = q1 N / r, as the issue states it."""
    c = q1 * N / r
    return ((2 + c) - math.sqrt((2 + c) ** 2 - 4)) / 2


def _feedback_radii(service: LiveService, spec: dict) -> np.ndarray:
    """|z|^N of the state-feedback poles that the design analysis reports."""
    report = _post(service, "/designs", spec)
    assert report.status_code == 200, report.text
    poles = np.array(report.json()["axes"]["x"]["feedback_eigenvalues"])
    return np.abs(poles[:, 0] + 1j * poles[:, 1]) ** N


def test_the_rule_matches_the_computed_poles_of_section_3_1(service: LiveService):
    for q1, error_path in ((10.0, "previous"), (10.0, "current"), (0.1, "current")):
        spec = _spec("ilc", 2, error_path, q1)
        answer = _post(service, "/designs/preview", spec)
        assert answer.status_code == 200, answer.text
        rule = answer.json()["axes"]["x"]["rule"]
        assert rule["c"] == q1 * N and "why_not" not in rule
        assert math.isclose(rule["contraction"], _root(q1, 1.0), rel_tol=1e-6)
        radii = _feedback_radii(service, spec)
        assert math.isclose(rule["measured"], float(np.median(radii)), rel_tol=1e-9)
        on_circle = float(np.mean(np.abs(radii / _root(q1, 1.0) - 1) < 0.01))
        assert math.isclose(rule["share_on_circle"], on_circle)
        if q1 / 0.01 >= 1000:  # q2 << q1: the bulk on the circle (the rest: modes near the plant's zeros)
            assert abs(rule["measured"] / rule["contraction"] - 1) < 1e-3 and rule["share_on_circle"] > 0.9
        else:  # q1 / q2 = 10: the plant term of the spectral factor moves the bulk inwards, by 3 % here
            assert 0.9 < rule["measured"] / rule["contraction"] < 1 and rule["share_on_circle"] < 0.6


def test_the_rule_says_where_it_does_not_hold(service: LiveService):
    for mode, models in (("rc", 2), ("rc", 1), ("ilc", 1)):
        answer = _post(service, "/designs/preview", _spec(mode, models, "current", 10.0))
        assert answer.status_code == 200, answer.text
        rule = answer.json()["axes"]["x"]["rule"]
        assert "Section 3.1" in rule["why_not"]
        assert rule["share_on_circle"] < 0.1 and rule["measured"] > 100 * rule["contraction"]


def test_the_slowest_mode_is_the_analysis_one_and_hinf_says_what_the_prediction_did(service: LiveService):
    for spec in (_spec("rc", 2, "current", 1000.0), _spec("ilc", 2, "current", 0.1)):
        body = _post(service, "/designs/preview", {**spec, "trials": 20}).json()["axes"]["x"]
        analysis = _post(service, "/designs", spec).json()["axes"]["x"]
        slowest, first = body["slowest"], analysis["slowest_modes"][0]  # one definition: the closed loop's
        eigs = np.array(analysis["eigenvalues"])
        assert slowest["abs"] == first["abs"]
        assert math.isclose(first["abs"], float(np.abs(eigs[:, 0] + 1j * eigs[:, 1]).max()), rel_tol=1e-15)
        assert slowest["part"] == first["part"] and slowest["frequency_hz"] == first["frequency_hz"]
        assert math.isclose(slowest["decay_trials"], -1 / (N * math.log(slowest["abs"])), rel_tol=1e-9)
        assert math.isclose(slowest["decay_trials"], first["decay_samples"] / N, rel_tol=1e-12)
        assert math.isclose(body["h"]["hinf"], analysis["h"]["hinf"], rel_tol=1e-9)
        assert body["h"]["holds"] == analysis["h"]["holds"]
    # Section 3.1's slowest mode with these weights is an estimator mode near the plant's 25.5 Hz zeros, far
    # slower than any state-feedback pole; ||H||_inf > 1 (condition (18) not met), yet the predicted MSE falls
    assert slowest["part"] == "estimator" and abs(slowest["frequency_hz"] - 26) < 1 and slowest["decay_trials"] > 100
    assert body["h"]["holds"] is False and body["h"]["predicted"] == "falls"


def test_the_predicted_mse_is_the_runs(service: LiveService):
    spec = _spec("ilc", 2, "previous", 10.0, trials=12, noise={"std": 1e-5, "seed": 3})
    predicted = _post(service, "/designs/preview", spec).json()["mse"]
    created = httpx.post(f"{service.url}/api/runs", json={"spec": spec}, headers=CLIENT_HEADERS, timeout=30)
    assert created.status_code == 202, created.text
    run_id = created.json()["id"]
    assert wait_status(service.url, run_id, {"done", "failed"})["status"] == "done"
    measured = httpx.get(f"{service.url}/api/runs/{run_id}/metrics", timeout=30).json()["mse"]
    np.testing.assert_allclose(predicted, measured, rtol=1e-12)


def test_a_long_run_has_no_curve_and_says_why(service: LiveService):
    spec = {key: value for key, value in _spec("ilc", 2, "previous", 10.0).items() if key != "axes"}
    body = _post(service, "/designs/preview", {**spec, "trials": 1000})  # three axes, 600 000 samples
    assert body.status_code == 200, body.text
    assert body.json()["mse"] is None and "600000 samples" in body.json()["mse_skipped"]


def test_a_bad_weight_is_named(service: LiveService):
    answer = _post(service, "/designs/preview", _spec("ilc", 2, "previous", -1.0))
    assert answer.status_code == 422
    error = answer.json()["detail"][0]  # a weight is a number or a list: one message per branch
    assert error["loc"][:4] == ["body", "spec", "weights", "q1"] and "greater than 0" in error["msg"]


def test_previews_beyond_the_slot_are_refused_not_queued(service: LiveService):
    spec = _spec("rc", 2, "current", 3.0)  # a design of its own: no remembered Riccati solution to reuse
    with ThreadPoolExecutor(6) as pool:
        answers = list(pool.map(lambda _i: _post(service, "/designs/preview", spec), range(6)))
    codes = sorted(a.status_code for a in answers)
    assert codes[0] == 200 and 429 in codes, codes
    refused = next(a for a in answers if a.status_code == 429)
    assert "try again" in refused.json()["detail"]
