"""The Riccati solver: residuals, agreement with scipy, and clear failures."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from ilcrc.engine import EngineError, design_axes
from ilcrc.engine.riccati import RESIDUAL_TOL, RiccatiError, dlqr, residual, scipy_dlqr


def test_gain_matches_scipy_on_random_systems(rng: np.random.Generator) -> None:
    for _ in range(10):
        n, p = rng.integers(2, 7), rng.integers(1, 3)
        a = rng.normal(size=(n, n)) * 0.6
        b = rng.normal(size=(n, p))
        q = np.diag(rng.uniform(0.1, 10, n))
        r = np.diag(rng.uniform(0.1, 10, p))
        sol = dlqr(a, b, q, r)
        x = linalg.solve_discrete_are(a, b, q, r)
        k = np.linalg.solve(r + b.T @ x @ b, b.T @ x @ a)
        assert sol.residual <= RESIDUAL_TOL
        np.testing.assert_allclose(sol.k, k, rtol=1e-8, atol=1e-10)
        assert np.max(np.abs(np.linalg.eigvals(a - b @ sol.k))) < 1


@pytest.mark.parametrize("mode,models", [("ilc", 2), ("rc", 2), ("rc", 1), ("ilc", 1)])
def test_gantry_designs_have_small_dare_residuals(mode: str, models: int) -> None:
    ((_, des),) = design_axes({"scheme": {"mode": mode, "models": models, "error_path": "current"}, "axes": {"x": {}}})
    for name, sol in des.lqr.items():
        assert sol.residual <= RESIDUAL_TOL, name
        assert np.all(np.isfinite(sol.k))


def test_residual_is_recomputed_not_trusted() -> None:
    a, b, q, r = np.array([[1.1]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]])
    sol = dlqr(a, b, q, r)
    assert residual(a, b, q, r, sol.x) == pytest.approx(sol.residual)
    assert residual(a, b, q, r, sol.x + 0.1) > 1e-3


def test_unstabilisable_pair_raises() -> None:
    a = np.diag([1.2, 0.5])
    b = np.array([[0.0], [1.0]])  # the unstable mode is not reachable
    with pytest.raises(RiccatiError):
        dlqr(a, b, np.eye(2), np.eye(1))


def test_scipy_dlqr_is_the_plain_scipy_baseline(rng: np.random.Generator) -> None:
    """The benchmark designs with solver=scipy_dlqr: scipy's own answer, symmetrised, and its gain."""
    a = rng.standard_normal((6, 6))
    b = rng.standard_normal((6, 2))
    q, r = np.eye(6), np.eye(2)
    base = scipy_dlqr(a, b, q, r)
    assert base.solver == "scipy"
    x = linalg.solve_discrete_are(a, b, q, r)
    np.testing.assert_array_equal(base.x, 0.5 * (x + x.T))
    ours = dlqr(a, b, q, r)
    assert ours.solver == "sda"
    np.testing.assert_allclose(ours.k, base.k, rtol=1e-8, atol=1e-10)


def test_a_retune_reuses_the_estimator_solution() -> None:
    """Changing q1 re-solves the state feedback only; the remembered solutions (X) are read-only."""
    spec = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "samples": 30, "axes": {"x": {}}}
    ((_, first),) = design_axes(spec)
    ((_, second),) = design_axes({**spec, "weights": {"q1": 3.0, "q2": 0.01, "r": 1.0}})
    assert second.lqr["Lo"].x is first.lqr["Lo"].x
    np.testing.assert_array_equal(second.lqr["Lo"].k, first.lqr["Lo"].k)
    assert not np.allclose(second.lqr["K"].k, first.lqr["K"].k)
    with pytest.raises(ValueError):
        first.lqr["K"].x[0, 0] = 0.0


@pytest.mark.parametrize("r", [np.diag([1.0, 0.0]), np.zeros((2, 2)), np.array([[1.0, 1.0], [1.0, 1.0]])])
def test_a_singular_r_is_solved_as_scipy_solves_it(rng: np.random.Generator, r: np.ndarray) -> None:
    """The doubling and spectral methods need R^-1 (they raised numpy's LinAlgError); scipy's extended pencil
    needs only R + B^T X B invertible, and dlqr's answer is its, checked like any other."""
    a, b, q = rng.normal(size=(4, 4)), rng.normal(size=(4, 2)), np.eye(4)
    sol = dlqr(a, b, q, r)
    x = linalg.solve_discrete_are(a, b, q, r)
    np.testing.assert_allclose(sol.x, x, rtol=1e-9, atol=1e-12 * np.abs(x).max())
    assert sol.residual <= RESIDUAL_TOL and sol.solver == "scipy"
    assert np.max(np.abs(np.linalg.eigvals(a - b @ sol.k))) < 1


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (([[1.1, 0.0]], [[1.0]], [[1.0]], [[1.0]]), "a"),
        (([[1.1]], [[np.nan]], [[1.0]], [[1.0]]), "b"),
        ((np.eye(2), np.ones((2, 1)), [[1.0, 2.0], [0.0, 1.0]], [[1.0]]), "q"),
        (([[1.1]], [[1.0]], [[1.0]], [[-1.0]]), "r"),
        (([[1.1]], [[1.0]], [[1.0]], [[1j]]), "r"),
        (([[1.1]], [[1.0]], [[1.0]], [1.0]), "r"),
    ],
)
def test_arguments_that_are_not_a_dare_are_refused_naming_them(args: tuple, field: str) -> None:
    with pytest.raises(RiccatiError) as info:
        dlqr(*args)
    assert info.value.field == field and isinstance(info.value, EngineError)


def test_r_singular_where_x_does_not_weigh_is_said_so() -> None:
    """B's second input reaches nothing and R does not weigh it: R + B^T X B is singular, no gain exists."""
    a, b = np.diag([0.5, 1.2]), np.array([[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(RiccatiError) as info:
        dlqr(a, b, np.eye(2), np.diag([1.0, 0.0]))
    assert info.value.message
