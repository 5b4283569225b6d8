"""The compiled reduced pencil (`riccati.pencil`) against its definition, and the spectral solver built on it
against an independent reference (dense SDA + two Kleinman steps by scipy's Lyapunov solver) to 1e-10 on
the seven variants and the hard weights: high q1/q2 ratios both ways, the slow 3.2 estimators."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from ilcrc.engine import solutions
from ilcrc.engine.riccati import defect, gain, pencil, residual, spectral

from .cases import SCHEMES, riccati_problems


def _distinct_large(specs: list[dict]) -> list[tuple[np.ndarray, ...]]:
    seen: dict[str, tuple[np.ndarray, ...]] = {}
    for spec in specs:
        for problem in riccati_problems(spec):
            if problem[0].shape[0] > 50:
                seen.setdefault(solutions.key(*problem), problem)
    return list(seen.values())


def _reference(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
    """X by scipy's DARE solver, then three Newton (Kleinman) steps D - Ac^T D Ac = defect(X) by scipy's
    Lyapunov solver (each squares the error): a residual of 1e-16 where scipy alone is at 1e-10 on the slow
    duals."""
    x = linalg.solve_discrete_are(a, b, q, r)
    x = 0.5 * (x + x.T)
    for _ in range(3):
        closed = a - b @ gain(a, b, r, x)
        step = linalg.solve_discrete_lyapunov(closed.T, defect(a, b, q, r, x))
        x = x + 0.5 * (step + step.T)
    assert residual(a, b, q, r, x) <= 1e-14
    return x


def _spec(scheme: dict, samples: int = 200, weights: dict | None = None) -> dict:
    spec = {"scheme": scheme, "samples": samples, "axes": {"x": {}}}
    return spec if weights is None else spec | {"weights": weights}


_RC2 = [s for s in SCHEMES if s["mode"] == "rc" and s["models"] == 2]
_HARD = (
    [_spec(s, 100, {"q1": 100.0, "q2": 0.01, "r": 1.0}) for s in SCHEMES[:3]]  # q1/q2 = 1e4
    + [_spec(s, 100, {"q1": 1.0, "q2": 1e-3, "r": 0.01}) for s in _RC2]
    + [_spec(s, 100, {"q1": 0.001, "q2": 10.0, "r": 1.0}) for s in _RC2]  # q1/q2 = 1e-4
)


@pytest.mark.parametrize(
    "specs",
    [[_spec(s) for s in SCHEMES], _HARD],
    ids=["seven-variants-n200", "hard-weights"],
)
def test_gains_equal_the_refined_reference_to_1e_10(specs) -> None:
    problems = _distinct_large(specs)
    assert len(problems) >= 8
    for a, b, q, r in problems:
        x, _, _ = spectral.solve(a, b, q, r)  # (uncertified where a pole is within rounding of |lam| = 1:
        assert x is not None  # dlqr then checks A - BK by its eigenvalues, as before)
        k = gain(a, b, r, 0.5 * (x + x.T))
        k_ref = gain(a, b, r, _reference(a, b, q, r))
        assert np.linalg.norm(k - k_ref) <= 1e-10 * np.linalg.norm(k_ref)


def _direct_m(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, lam: complex) -> np.ndarray:
    """M(lam) = I - [[-P1 E, lam P1 G], [-P2 E, lam (P2 G + P3 E^T)]] from n x n inverses (no closed forms)."""
    system = spectral.DelayLineSystem.of(a, b, q, r)
    assert system is not None
    n, line = a.shape[0], slice(system.start, system.start + system.taps)
    shift = np.zeros_like(a)
    shift[line, line] = a[line, line]
    p1 = np.linalg.inv(shift - lam * np.eye(n))
    p3 = np.linalg.inv(np.eye(n) - lam * shift.T)
    p2 = p3 @ q @ p1
    e = a - shift
    g = b @ np.linalg.solve(r, b.T)
    phi = np.block([[-p1 @ e, lam * p1 @ g], [-p2 @ e, lam * (p2 @ g + p3 @ e.T)]])
    both = np.r_[system.sigma, n + system.sigma]
    return np.eye(2 * len(system.sigma)) - phi[np.ix_(both, both)]


def test_the_compiled_m_and_its_log_derivative_are_their_definitions() -> None:
    (a, b, q, r), *_ = _distinct_large([_spec(SCHEMES[2], samples=60)])  # rc-2-current's K
    system = spectral.DelayLineSystem.of(a, b, q, r)
    assert system is not None
    lam = np.array([0.9 + 0.2j, -0.5 + 0.7j, 0.99j, 0.3 - 0.1j])
    zeta = 1 - lam**system.taps
    compiled = system.reduced(lam, zeta)
    for one, m in zip(lam, compiled, strict=True):
        direct = _direct_m(a, b, q, r, complex(one))
        assert np.linalg.norm(m - direct) <= 1e-12 * np.linalg.norm(direct)
    # chi'/chi = sum over the pencil's 2n eigenvalues (the closed-loop poles p and their reflections 1/p)
    x, _, _ = spectral.solve(a, b, q, r)
    poles = np.linalg.eigvals(a - b @ gain(a, b, r, x))
    expected = np.sum(1 / (lam[:, None] - poles[None, :]) + 1 / (lam[:, None] - 1 / poles[None, :]), axis=1)
    assert np.allclose(system.log_derivative(lam, zeta), expected, rtol=1e-9, atol=0)


def test_null_vectors_span_m_at_the_poles() -> None:
    """At each pole M(lam) is singular; the null vector found annihilates it to rounding (relative to M)."""
    for a, b, q, r in _distinct_large([_spec(s, samples=60) for s in _RC2]):
        system = spectral.DelayLineSystem.of(a, b, q, r)
        _, _, poles = spectral.solve(a, b, q, r)
        assert system is not None and poles is not None
        zeta = -np.expm1(system.taps * np.log(poles))
        m = system.reduced(poles, zeta)
        z = pencil.null_vectors(m)
        misfit = np.linalg.norm(np.einsum("kij,kj->ki", m, z), axis=1) / np.linalg.norm(z, axis=1)
        assert np.all(misfit <= 1e-9 * np.linalg.norm(m, axis=(1, 2)))
