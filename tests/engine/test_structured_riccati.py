"""The structured SDA (sparse + low-rank first doublings): residuals, agreement with scipy and the dense
SDA on all four augmented structures and their duals, and its failures falling back or raising."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from ilcrc.engine import solutions
from ilcrc.engine.riccati import (
    METHODS,
    RESIDUAL_TOL,
    Attempt,
    Method,
    RiccatiError,
    dense_sda,
    dlqr,
    residual,
    structured_sda,
)
from ilcrc.engine.riccati.structured import worth_trying

from .cases import STRUCTURES, coupled_mimo, plant_spec, riccati_problems


def _gain(a, b, q, r, x):
    return np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a)


@pytest.mark.parametrize("mode,models,error_path", STRUCTURES)
def test_matches_scipy_on_every_augmented_system(mode, models, error_path) -> None:
    spec = {"scheme": {"mode": mode, "models": models, "error_path": error_path}, "samples": 100, "axes": {"x": {}}}
    problems = [p for p in riccati_problems(spec) if p[0].shape[0] > 50]
    assert problems
    for a, b, q, r in problems:
        x, certified = structured_sda(a, b, q, r)
        assert x is not None and certified
        x = 0.5 * (x + x.T)
        assert residual(a, b, q, r, x) <= RESIDUAL_TOL
        k = _gain(a, b, q, r, x)
        x_dense, _ = dense_sda(a, b, q, r)
        k_dense = _gain(a, b, q, r, 0.5 * (x_dense + x_dense.T))
        assert np.linalg.norm(k - k_dense) <= 1e-8 * np.linalg.norm(k_dense)
        # scipy, the independent reference: to 1e-8 where its own residual is <= 1e-12. On the slow duals it
        # is less accurate than either SDA (3.1 Lo: residual 2e-10, gain 5e-8 away; 3.2 Lo previous:
        # residual 7e-12, gain 1.3e-8 away; both SDAs: residuals ~1e-14, agreeing to 1e-12), so 1e-6 there.
        x_ref = linalg.solve_discrete_are(a, b, q, r)
        accurate = residual(a, b, q, r, 0.5 * (x_ref + x_ref.T)) <= 1e-12
        k_ref = _gain(a, b, q, r, x_ref)
        assert np.linalg.norm(k - k_ref) <= (1e-8 if accurate else 1e-6) * np.linalg.norm(k_ref)


def test_mimo_plant_with_feedthrough() -> None:
    plant = coupled_mimo(feedthrough=True)
    spec = {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "samples": 60,
        "axes": {"x": {"plant": plant_spec(plant)}},
    }
    problems = [p for p in riccati_problems(spec) if p[0].shape[0] > 50]
    assert len(problems) == 2
    for a, b, q, r in problems:
        x, certified = structured_sda(a, b, q, r)
        assert x is not None and certified
        x = 0.5 * (x + x.T)
        x_ref = linalg.solve_discrete_are(a, b, q, r)
        assert residual(a, b, q, r, 0.5 * (x_ref + x_ref.T)) <= RESIDUAL_TOL
        k_ref = _gain(a, b, q, r, x_ref)
        assert np.linalg.norm(_gain(a, b, q, r, x) - k_ref) <= 1e-8 * np.linalg.norm(k_ref)


def test_at_n_200_it_agrees_with_the_dense_sda() -> None:
    spec = {"scheme": {"mode": "ilc", "models": 2, "error_path": "previous"}, "samples": 200, "axes": {"x": {}}}
    for a, b, q, r in riccati_problems(spec):
        x, certified = structured_sda(a, b, q, r)
        assert x is not None and certified
        x = 0.5 * (x + x.T)
        assert residual(a, b, q, r, x) <= RESIDUAL_TOL
        x_dense, _ = dense_sda(a, b, q, r)
        k_dense = _gain(a, b, q, r, 0.5 * (x_dense + x_dense.T))
        assert np.linalg.norm(_gain(a, b, q, r, x) - k_dense) <= 1e-8 * np.linalg.norm(k_dense)


def test_small_or_dense_systems_keep_the_dense_sda() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(150, 150)) * 0.05
    assert not worth_trying(a)
    assert not worth_trying(np.eye(20))


def _shift_with_unstable_uncontrollable_mode(n: int = 150) -> tuple[np.ndarray, ...]:
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = np.eye(n, k=1)
    a[n - 1, 0] = 1.0
    a[n, n] = 1.5  # not reached by b: not stabilisable
    b = np.zeros((n + 1, 1))
    b[n - 1, 0] = 1.0
    return a, b, np.eye(n + 1), np.eye(1)


def test_not_stabilisable_fails_clearly() -> None:
    a, b, q, r = _shift_with_unstable_uncontrollable_mode()
    assert worth_trying(a)
    x, certified = structured_sda(a, b, q, r)
    assert not certified
    assert x is None or not residual(a, b, q, r, 0.5 * (x + x.T)) <= RESIDUAL_TOL
    with pytest.raises(RiccatiError):
        dlqr(a, b, q, r)


def test_a_bad_structured_answer_falls_back_to_the_dense_sda() -> None:
    spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "samples": 100, "axes": {"x": {}}}
    a, b, q, r = riccati_problems(spec)[0]
    solutions.forget()  # the design above remembered its answer
    dense = METHODS[-1]  # without the spectral route, and a structured SDA that answers badly
    wrong = Method("sda-structured", lambda *args: Attempt(np.eye(a.shape[0]), True))
    sol = dlqr(a, b, q, r, methods=(wrong, dense))
    assert sol.solver == "sda" and sol.residual <= RESIDUAL_TOL
    solutions.forget()
    failing = Method("sda-structured", lambda *args: Attempt(None, False))
    assert dlqr(a, b, q, r, methods=(failing, dense)).solver == "sda"


def test_unstable_open_loop_leaves_the_structured_form_early_and_stays_accurate() -> None:
    n = 200
    a = np.zeros((n + 2, n + 2))
    a[:n, :n] = np.eye(n, k=1)
    a[n - 1, 0] = 1.0
    a[n:, n:] = [[1.3, 0.2], [0.0, 0.9]]  # an unstable "plant" driven by the shift's first state
    a[n, 0] = 1.0
    b = np.zeros((n + 2, 1))
    b[n - 1, 0] = 1.0
    b[n + 1, 0] = 0.5
    q, r = np.eye(n + 2), np.eye(1)
    sol = dlqr(a, b, q, r, methods=METHODS[1:])  # without the spectral route
    assert sol.solver == "sda-structured" and sol.residual <= RESIDUAL_TOL
    x_dense, _ = dense_sda(a, b, q, r)
    k_dense = _gain(a, b, q, r, 0.5 * (x_dense + x_dense.T))
    assert np.linalg.norm(sol.k - k_dense) <= 1e-8 * np.linalg.norm(k_dense)
