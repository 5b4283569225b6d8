"""The internal model Phi of (24): its transfer function is (z^N I - I)^-1 or (I - z^-N I)^-1."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine.internal_model import InternalModel


@pytest.mark.parametrize("error_path", ["previous", "current"])
@pytest.mark.parametrize("channels", [1, 3])
def test_transfer_function_matches_closed_form(error_path: str, channels: int, rng: np.random.Generator) -> None:
    n = 12
    im = InternalModel(n, channels, error_path)
    a, b, c, d = im.matrices()
    for _ in range(5):
        z = complex(*rng.uniform(-1.5, 1.5, 2))
        tf = c @ np.linalg.solve(z * np.eye(im.order) - a, b) + d
        closed = (
            np.linalg.inv(z**n * np.eye(channels) - np.eye(channels))
            if error_path == "previous"
            else np.linalg.inv(np.eye(channels) - z ** (-n) * np.eye(channels))
        )
        np.testing.assert_allclose(tf, closed, rtol=1e-9, atol=1e-12)
        assert im.transfer(z) == pytest.approx(closed[0, 0], rel=1e-9)


def test_poles_are_the_nth_roots_of_unity() -> None:
    a, *_ = InternalModel(8, 1, "previous").matrices()
    eigs = np.linalg.eigvals(a)
    np.testing.assert_allclose(np.abs(eigs), 1.0, atol=1e-12)
    np.testing.assert_allclose(eigs**8, 1.0, atol=1e-9)


def test_periodic_signal_is_generated_by_the_autonomous_model() -> None:
    """(23): with no input, w(i) = C_w x_w(i) repeats the initial state with period N."""
    n = 7
    a, _, c, _ = InternalModel(n, 1, "previous").matrices()
    x = np.arange(1.0, n + 1)
    out = []
    for _ in range(3 * n):
        out.append((c @ x)[0])
        x = a @ x
    np.testing.assert_array_equal(out[:n], out[n : 2 * n])
    np.testing.assert_array_equal(out[:n], np.arange(1.0, n + 1))
