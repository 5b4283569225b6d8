"""The DARE from the closed-loop poles: agreement with the SDA and scipy on every augmented structure,
the poles being A - BK's eigenvalues, dlqr using it for every variant, and what it leaves to the SDA."""

from __future__ import annotations

from functools import partial

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import linalg

from ilcrc.engine import EngineError, design_axes, solutions
from ilcrc.engine.riccati import METHODS, RESIDUAL_TOL, RiccatiError, dense_sda, dlqr, gain, residual, spectral
from ilcrc.engine.threads import one_blas_thread

from .cases import SCHEMES, STRUCTURES, coupled_mimo, plant_spec, riccati_problems, scheme_id


@pytest.fixture(autouse=True)
def _nothing_remembered() -> None:
    """These tests ask which solver ran: a remembered solution would answer with the solver that stored it."""
    solutions.forget()


def _large(spec: dict) -> list[tuple[np.ndarray, ...]]:
    return [p for p in riccati_problems(spec) if p[0].shape[0] > 50]


@pytest.mark.parametrize("mode,models,error_path", STRUCTURES)
def test_matches_the_sda_and_scipy_on_every_augmented_system(mode, models, error_path) -> None:
    spec = {"scheme": {"mode": mode, "models": models, "error_path": error_path}, "samples": 100, "axes": {"x": {}}}
    problems = _large(spec)
    assert problems
    for a, b, q, r in problems:
        x, certified, _ = spectral.solve(a, b, q, r)
        assert x is not None and certified
        assert residual(a, b, q, r, x) <= RESIDUAL_TOL
        k = gain(a, b, r, x)
        x_sda, _ = dense_sda(a, b, q, r)
        k_sda = gain(a, b, r, 0.5 * (x_sda + x_sda.T))
        assert np.linalg.norm(k - k_sda) <= 1e-8 * np.linalg.norm(k_sda)
        # scipy: to 1e-8 where its own residual is <= 1e-12; on the slow duals it is the least accurate of the
        # three (see test_structured_riccati), so 1e-6 there.
        x_ref = linalg.solve_discrete_are(a, b, q, r)
        accurate = residual(a, b, q, r, 0.5 * (x_ref + x_ref.T)) <= 1e-12
        k_ref = gain(a, b, r, x_ref)
        assert np.linalg.norm(k - k_ref) <= (1e-8 if accurate else 1e-6) * np.linalg.norm(k_ref)


def test_its_poles_are_the_closed_loop_eigenvalues() -> None:
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "samples": 120, "axes": {"x": {}}}
    for a, b, q, r in _large(spec):
        system = spectral.DelayLineSystem.of(a, b, q, r)
        assert system is not None and system.taps == 120 and len(system.sigma) <= 10
        x, _, poles = spectral.solve(a, b, q, r)
        eigenvalues = np.linalg.eigvals(a - b @ gain(a, b, r, x))
        distance = np.abs(poles[:, None] - eigenvalues[None, :])
        assert np.max(np.min(distance, axis=1)) <= 1e-9
        assert len(set(np.argmin(distance, axis=1))) == a.shape[0]  # each eigenvalue once


def test_poles_within_1e_4_of_the_circle_are_certified_and_eig_agrees() -> None:
    """The RC-2 previous-error estimator at N = 1200 has poles 4e-5 from the unit circle, inside the first
    certificate's bound ||U^-1|| ||f_j||: the second, from U^-1 F itself, certifies it (dlqr then skips the
    O(n^3) eig), and the eigenvalues agree that A - BK is Schur."""
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "previous"}, "samples": 1200, "axes": {"x": {}}}
    a, b, q, r = riccati_problems(spec)[-1]
    x, certified, poles = spectral.solve(a, b, q, r)
    assert x is not None and certified
    assert 1 - np.max(np.abs(poles)) < 1e-4
    radius = np.max(np.abs(one_blas_thread(np.linalg.eigvals)(a - b @ gain(a, b, r, x))))  # (two threads: 5x slower)
    assert radius < 1.0 and abs(radius - np.max(np.abs(poles))) <= 1e-9


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_dlqr_uses_it_for_every_variant_at_n_200(scheme) -> None:
    spec = {"scheme": scheme, "samples": 200, "axes": {"x": {}}}
    problems = _large(spec)
    assert problems
    for a, b, q, r in problems:
        sol = dlqr(a, b, q, r)
        assert sol.solver == "spectral" and sol.residual <= RESIDUAL_TOL


def test_an_unstable_plant_block_and_a_shift_transposed() -> None:
    n = 150
    a = np.zeros((n + 2, n + 2))
    a[:n, :n] = np.eye(n, k=-1)  # the transposed shift
    a[0, n - 1] = 1.0
    a[n:, n:] = [[1.3, 0.2], [0.0, 0.9]]  # an unstable "plant" driven by the line's first state
    a[n, 0] = 1.0
    b = np.zeros((n + 2, 1))
    b[0, 0] = 1.0
    b[n + 1, 0] = 0.5
    q, r = np.diag(np.r_[np.full(n, 0.3), 1.0, 2.0]), np.eye(1)
    x, certified, _ = spectral.solve(a, b, q, r)
    assert x is not None and certified and residual(a, b, q, r, x) <= 1e-12
    x_sda, _ = dense_sda(a, b, q, r)
    k_sda = gain(a, b, r, 0.5 * (x_sda + x_sda.T))
    assert np.linalg.norm(gain(a, b, r, x) - k_sda) <= 1e-8 * np.linalg.norm(k_sda)


def test_what_it_does_not_take_goes_to_the_sda() -> None:
    # weights that vary along the line are not q I there; a MIMO plant has two lines
    varying = {
        "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
        "samples": 100,
        "weights": {"q1": np.linspace(0.05, 0.2, 100).tolist(), "q2": 0.01, "r": 1.0},
        "axes": {"x": {}},
    }
    mimo = {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "samples": 60,
        "axes": {"x": {"plant": plant_spec(coupled_mimo())}},
    }
    for spec in (varying, mimo):
        for a, b, q, r in _large(spec):
            if spectral.DelayLineSystem.of(a, b, q, r) is None:
                sol = dlqr(a, b, q, r)
                assert sol.solver != "spectral" and sol.residual <= RESIDUAL_TOL
    a, b, q, r = _large(varying)[0]
    assert spectral.DelayLineSystem.of(a, b, q, r) is None
    assert spectral.solve(np.eye(30) * 0.5, np.ones((30, 1)), np.eye(30), np.eye(1)) == (None, False, None)


def test_a_pair_that_cannot_be_stabilised_is_refused() -> None:
    n = 150
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = np.eye(n, k=1)
    a[n - 1, 0] = 1.0
    a[n, n] = 1.5  # not reached by b
    a[n, 0] = 0.0
    b = np.zeros((n + 1, 1))
    b[n - 1, 0] = 1.0
    q, r = np.eye(n + 1), np.eye(1)
    x, certified, _ = spectral.solve(a, b, q, r)
    assert not certified
    assert x is None or not residual(a, b, q, r, x) <= RESIDUAL_TOL
    with pytest.raises(RiccatiError):
        dlqr(a, b, q, r)


def test_designs_through_it_equal_the_sda_designs_to_the_digits_reported() -> None:
    spec = {
        "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
        "samples": 200,
        "trials": 20,
        "axes": {"x": {}},
    }
    ((_, by_poles),) = design_axes(spec)
    solutions.forget()
    ((_, sda),) = design_axes(spec, solver=partial(dlqr, methods=METHODS[1:]))  # without the spectral route
    for name in ("K", "Lo"):
        assert by_poles.lqr[name].solver == "spectral" and sda.lqr[name].solver != "spectral"
        k, k_sda = by_poles.gains[name], sda.gains[name]
        assert np.linalg.norm(k - k_sda) <= 1e-9 * np.linalg.norm(k_sda)


@st.composite
def _plants(draw: st.DrawFn) -> dict:
    order = draw(st.integers(1, 3))
    poles = [draw(st.floats(-1.3, 1.3)) for _ in range(order)]  # some outside the unit circle
    num = [draw(st.floats(0.05, 2.0))] + [draw(st.floats(-0.95, 0.95)) for _ in range(draw(st.integers(0, order - 1)))]
    return {"num": num, "den": np.poly(poles).tolist(), "dt": 0.01}


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    plant=_plants(),
    structure=st.sampled_from(STRUCTURES),
    q1=st.floats(1e-3, 1e3),
    q2=st.floats(1e-3, 1e3),
    r=st.floats(1e-3, 1e3),
    n=st.integers(16, 40),
)
def test_random_plants_and_weights_an_answer_is_right_or_none(plant, structure, q1, q2, r, n) -> None:
    mode, models, error_path = structure
    reference = np.sin(np.pi * np.arange(n) / n) ** 2
    spec = {
        "scheme": {"mode": mode, "models": models, "error_path": error_path},
        "plant": plant,
        "reference": reference.tolist(),
        "weights": {"q1": q1, "q2": q2, "r": r},
    }
    try:
        problems = riccati_problems(spec)
    except EngineError:
        return  # not designable (e.g. a plant zero on z^N = 1): the SDA and scipy refused it too
    for a, b, q, r_ in problems:
        x, certified, poles = spectral.solve(a, b, q, r_)
        if x is None or not residual(a, b, q, r_, x) <= RESIDUAL_TOL:
            continue  # dlqr goes on to the SDA
        k = gain(a, b, r_, x)
        if certified:
            assert np.max(np.abs(np.linalg.eigvals(a - b @ k))) < 1.0
            assert np.max(np.abs(poles)) < 1.0
        x_sda, _ = dense_sda(a, b, q, r_)
        if x_sda is not None and residual(a, b, q, r_, 0.5 * (x_sda + x_sda.T)) <= 1e-12:
            k_sda = gain(a, b, r_, 0.5 * (x_sda + x_sda.T))
            assert np.linalg.norm(k - k_sda) <= 1e-6 * max(1.0, np.linalg.norm(k_sda))


@pytest.mark.parametrize("mode,models,error_path", STRUCTURES)
def test_the_newton_step_brings_the_residual_to_rounding(monkeypatch, mode, models, error_path) -> None:
    spec = {"scheme": {"mode": mode, "models": models, "error_path": error_path}, "samples": 100, "axes": {"x": {}}}
    problems = _large(spec)
    monkeypatch.setattr(spectral, "REFINE_ABOVE", 0.0)  # refine every answer
    for a, b, q, r in problems:
        x, certified, _ = spectral.solve(a, b, q, r)
        assert x is not None and certified and residual(a, b, q, r, x) <= 1e-14
        x_sda, _ = dense_sda(a, b, q, r)
        k_sda = gain(a, b, r, 0.5 * (x_sda + x_sda.T))
        assert np.linalg.norm(gain(a, b, r, x) - k_sda) <= 1e-10 * np.linalg.norm(k_sda)
