"""The band-limited internal model (docs/design.md, section 2.1): the DC term and harmonics 1..H of the period,
2H + 1 states per channel, designed and run like the N-tap model; harmonics above H are not learned."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from ilcrc.engine import run
from ilcrc.engine.errors import DesignError
from ilcrc.engine.internal_model import InternalModel


def _kept_poles(n: int, harmonics: int, z: complex) -> complex:
    """The definition: 1/(z^N - 1) = sum_k (w_k / N) / (z - w_k) over the N-th roots of unity w_k, with only
    k = 0, +-1 .. +-H kept."""
    k = np.r_[0, np.arange(1, harmonics + 1), -np.arange(1, harmonics + 1)]
    w = np.exp(2j * np.pi * k / n)
    return complex(np.sum(w / n / (z - w)))


@pytest.mark.parametrize("error_path", ["previous", "current"])
@pytest.mark.parametrize(("n", "harmonics"), [(12, 0), (12, 3), (200, 30)])
def test_its_transfer_function_is_the_delay_lines_with_only_the_kept_poles(
    n: int, harmonics: int, error_path: str, rng: np.random.Generator
) -> None:
    im = InternalModel(n, 2, error_path, harmonics)
    a, b, c, d = im.matrices()
    assert im.order == 2 * (2 * harmonics + 1)
    for _ in range(4):
        z = complex(*rng.uniform(-1.5, 1.5, 2))
        tf = c @ np.linalg.solve(z * np.eye(im.order) - a, b) + d
        expected = _kept_poles(n, harmonics, z) + im.d_w
        np.testing.assert_allclose(tf, expected * np.eye(2), rtol=1e-9, atol=1e-12)
        assert im.transfer(z) == pytest.approx(expected, rel=1e-9)


def test_with_every_harmonic_below_nyquist_it_is_the_n_tap_model() -> None:
    """N odd: harmonics 1 .. (N - 1)/2 and DC are all N poles, so the band-limited model is (z^N - 1)^-1 itself."""
    n = 11
    full, band = InternalModel(n, 1, "previous"), InternalModel(n, 1, "previous", 5)
    for z in (0.3 + 1.1j, -1.2 + 0.2j, 2.0):
        assert band.transfer(z) == pytest.approx(full.transfer(z), rel=1e-10)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(band.matrices()[0]) ** n), np.ones(n), atol=1e-9)


def test_too_many_harmonics_are_refused_under_their_field() -> None:
    with pytest.raises(DesignError) as info:
        run({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "internal_model": {"harmonics": 100}})
    assert info.value.field == "internal_model.harmonics"
    with pytest.raises(ValidationError, match="internal_model"):
        run({"scheme": {"family": "p-type"}, "internal_model": {"harmonics": 3}})


def test_rc_does_not_learn_the_harmonics_above_the_cut_off() -> None:
    """The price, in RC's periodic steady state: after 200 periods the band-limited model (H = 10, 5 Hz) has
    learned the harmonics up to H like the N-tap model, and left those above H as they were in period 1, which
    the N-tap model removes. (ILC's trials are not periodic signals, so its spectrum has no such sharp edge.)"""
    harmonics = 10
    spectra = {}
    for name, extra in {"full": {}, "band": {"internal_model": {"harmonics": harmonics}}}.items():
        result = run({"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "axes": {"y": {}}, **extra})
        spectra[name] = np.abs(np.fft.rfft(result.axes["y"].e[:, :, 0], axis=1))
    band, full = spectra["band"], spectra["full"]
    low, high = slice(0, harmonics + 1), slice(harmonics + 1, None)
    assert np.linalg.norm(band[-1, low]) < 1e-3 * np.linalg.norm(band[0, low])
    assert np.linalg.norm(band[-1, high]) > 0.5 * np.linalg.norm(band[0, high])
    assert np.linalg.norm(full[-1, high]) < 1e-2 * np.linalg.norm(full[0, high])
