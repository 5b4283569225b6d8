"""Analysis: H(z) checked against an independent state-space cut of the delay chain and against the
characteristic equation, the 17 Hz modes, the lifted views of (5)-(9)."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import analyse, design_axes
from ilcrc.engine.analysis import LIFTED_STATES, equivalent_h
from ilcrc.engine.closed_loop import close_loop
from ilcrc.engine.freqresp import closed_loop_freqresp, freqresp
from ilcrc.engine.lifted import classical_update, lifted_plant
from ilcrc.engine.plants import Plant, gantry_axis

from .cases import SCHEMES, scheme_id


def _design(scheme: dict, samples: int = 30):
    spec = {"scheme": scheme, "samples": samples, "axes": {"x": {}}, "weights": {"q1": 1.0, "q2": 1.0, "r": 1.0}}
    return design_axes(spec)[0][1]


@pytest.mark.parametrize("scheme", [s for s in SCHEMES if not (s["mode"] == "ilc" and s["models"] == 1)], ids=scheme_id)
def test_h_equals_the_closed_loop_cut_at_the_delay_output(scheme: dict) -> None:
    """Replace every read of the delay-chain output x_w[0] by an input o and read what enters x_w[N-1]."""
    des = _design(scheme)
    loop = close_loop(des.plant, des.controller)
    n, big_n, ch = des.plant.n, des.n_samples, des.internal_model.channels
    out_idx = n + np.arange(ch) * big_n
    tail = out_idx + big_n - 1
    a_cut, b_o = loop.a.copy(), loop.a[:, out_idx].copy()
    a_cut[:, out_idx] = 0.0
    zs = np.exp(1j * np.linspace(0.05, 3.1, 9))
    brute = freqresp(a_cut, b_o, a_cut[tail], b_o[tail], zs)
    np.testing.assert_allclose(equivalent_h(des, zs), brute, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize("scheme", [s for s in SCHEMES if s["models"] == 1], ids=scheme_id)
def test_equivalent_system_poles_solve_the_characteristic_equation(scheme: dict) -> None:
    """Poles of (41)/(49) are where det(I - z^-N H(z)) = 0: the loop is z^-N I in feedback with H."""
    des = _design(scheme)
    lam = des.feedback_eigs[(np.abs(des.feedback_eigs) > 0.3) & (np.abs(des.feedback_eigs) < 0.999)]
    assert lam.size > 3
    h = equivalent_h(des, lam)
    for i, z in enumerate(lam):
        s = np.linalg.svd(np.eye(h.shape[1]) - z ** (-des.n_samples) * h[i], compute_uv=False)
        assert s[-1] <= 1e-7 * max(1.0, s[0])


@pytest.mark.parametrize("q1, slowest_abs", [(1.0, 0.99999), (1000.0, 0.9999)])
def test_rc_shows_the_slow_17_hz_modes(q1: float, slowest_abs: float) -> None:
    """Internal-model modes near the plant's 17 Hz zero pair are nearly uncontrollable: RC's slowest
    closed-loop modes sit there (|z| = 0.9999996 at q1 = 1; a 1000 times larger q1 only reaches 0.9999)."""
    spec = {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "axes": {"x": {}},
        "weights": {"q1": q1, "q2": 0.01, "r": 1.0},
    }
    report = analyse(spec)
    slowest = report["axes"]["x"]["slowest_modes"][0]
    assert slowest_abs < slowest["abs"] < 1.0
    assert slowest["frequency_hz"] == pytest.approx(17.0, abs=0.6)
    h = report["axes"]["x"]["h"]
    assert len(h["gain"]) == len(h["frequency_hz"]) and h["holds"] == (h["hinf"] < 1)


def test_ilc_report_has_the_lifted_map() -> None:
    report = analyse({"scheme": {"mode": "ilc", "models": 1, "error_path": "previous"}, "axes": {"y": {}}})
    lifted = report["axes"]["y"]["lifted"]
    assert lifted["carried_states"] == 200
    assert lifted["error_spectral_radius"] < 1.0 and lifted["converges"]
    assert lifted["error_spectral_radius"] <= lifted["spectral_radius"] + 1e-12
    assert lifted["monotonic"] == (lifted["error_map_norm"] < 1.0)


@pytest.mark.slow
def test_a_large_lifted_map_is_reported_as_not_analysed() -> None:
    """Past LIFTED_STATES carried states the report says why the lifted map is missing (its analysis
    would take minutes); the closed-loop spectrum, from the separated parts, is all there."""
    n = LIFTED_STATES // 2 + 1  # Section 3.1 carries both internal models: 2 N states
    report = analyse(
        {"scheme": {"mode": "ilc", "models": 2, "error_path": "previous"}, "samples": n, "axes": {"x": {}}}
    )["axes"]["x"]
    assert report["lifted"]["carried_states"] == 2 * n
    assert "more than the 1600 analysed" in report["lifted"]["skipped"]
    assert len(report["eigenvalues"]) == report["states"]["closed_loop"]


def test_eigenvalues_are_the_closed_loops() -> None:
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "samples": 30, "axes": {"x": {}}}
    ((_, des),) = design_axes(spec)
    got = np.array([complex(*z) for z in analyse(spec)["axes"]["x"]["eigenvalues"]])
    want = np.linalg.eigvals(close_loop(des.plant, des.controller).a)
    distance = np.abs(got[:, None] - want[None, :])
    assert got.size == want.size
    assert distance.min(axis=1).max() < 1e-7 and distance.min(axis=0).max() < 1e-7


def test_lifted_plant_matches_the_time_response() -> None:
    plant, n = gantry_axis(), 50
    g = lifted_plant(plant, n)
    u = np.random.default_rng(0).normal(size=n)
    x, y = np.zeros(plant.n), np.empty(n)
    for i in range(n):
        y[i] = (plant.c @ x + plant.d @ u[i : i + 1])[0]
        x = plant.a @ x + plant.b[:, 0] * u[i]
    np.testing.assert_allclose(g @ u, y, rtol=1e-10, atol=1e-14)
    assert np.allclose(np.triu(g, 1), 0.0)


def test_classical_update_distinguishes_convergence_from_monotonic_convergence() -> None:
    """P-type update (7) with Q = 0.5 D^-1 I: I - GQ is lower triangular with 0.5 on its diagonal, so it
    converges (9), but its 2-norm exceeds 1 (transient growth): the two checks are not the same."""
    plant = Plant.from_tf([1.0, 0.5], [1.0, -0.9], dt=0.01)  # D = 1
    g = lifted_plant(plant, 40)
    report = classical_update(g, 0.5 * np.eye(40))
    assert report["converges"] and report["spectral_radius"] == pytest.approx(0.5, abs=1e-9)
    assert report["norm"] > 1.0 and not report["monotonic"]


@pytest.mark.parametrize("step", [-1, 1])
def test_closed_loop_freqresp_matches_the_schur_form_of_f(step: int) -> None:
    """The partial-fraction evaluation over a delay line's eigenvalues (engine/freqresp.py) against the
    Schur form of the dense F = A - U Vt, for a shift and its transpose, with coupling into and out of the line."""
    rng = np.random.default_rng(0)
    big_n, off = 24, 3
    n = big_n + off
    a = np.zeros((n, n))
    a[(np.arange(big_n) + step) % big_n, np.arange(big_n)] = 1.0
    a[big_n:, big_n:] = 0.3 * rng.standard_normal((off, off))
    a[big_n:, 5] = rng.standard_normal(off)  # the rest reads a tap
    a[2, big_n] = 0.7  # and injects into one
    u, vt = 0.1 * rng.standard_normal((n, 2)), 0.1 * rng.standard_normal((2, n))
    b, c = rng.standard_normal((n, 1)), rng.standard_normal((1, n))
    zs = np.exp(1j * np.pi * (np.arange(64) + 0.5) / 64)
    expected = freqresp(a - u @ vt, b, c, np.zeros((1, 1)), zs)
    np.testing.assert_allclose(closed_loop_freqresp(a, u, vt, b, c, zs), expected, rtol=1e-11, atol=1e-12)


@pytest.mark.parametrize("mode", ["ilc", "rc"])
def test_two_model_h_at_the_gantry_default_matches_the_schur_form(mode: str) -> None:
    """At N = 200 (the default) H of Sections 3.1 and 3.2 through the delay line equals H from F's Schur form."""
    des = _design({"mode": mode, "models": 2, "error_path": "current"}, samples=200)
    k, lo, f = des.gains["K"], des.gains["Lo"], des.gains["F"]
    zs = np.exp(1j * np.pi * (np.arange(32) + 0.5) / 32)
    sign = 1.0 if mode == "ilc" else -1.0
    through_f = freqresp(f, lo, sign * k, np.zeros((k.shape[0], lo.shape[1])), zs)
    p = freqresp(des.plant.a, des.plant.b, des.plant.c, des.plant.d, zs)
    t = through_f @ p if mode == "ilc" else p @ through_f
    d_w = des.internal_model.d_w
    eye = np.eye(t.shape[1])
    np.testing.assert_allclose(equivalent_h(des, zs), eye - np.linalg.solve(eye + d_w * t, t), rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("family", ["p-type", "phase-lead", "gradient", "norm-optimal", "inverse", "plug-in-rc"])
def test_a_baselines_analysis_has_the_eigenvalues_of_the_map_it_iterates(family: str) -> None:
    """The largest |eigenvalue| reported is the condition's rho (which takes shortcuts: eigvalsh for symmetric
    maps, the diagonal for triangular ones), and a lifted ILC law's map has one eigenvalue per learnable sample."""
    report = analyse({"scheme": {"family": family}, "axes": {"x": {}}})["axes"]["x"]
    eigs = np.array(report["eigenvalues"])
    condition = report["condition"]
    rho = condition.get("q_spectral_radius", condition["spectral_radius"])
    assert np.max(np.hypot(eigs[:, 0], eigs[:, 1])) == pytest.approx(rho, rel=1e-9)
    if family != "plug-in-rc":
        assert len(eigs) == report["n_samples"] - condition["relative_degree"]
