"""Plants: the seed's gantry axis, and user plants in each of the three forms."""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest
from scipy import signal

from ilcrc.engine import run
from ilcrc.engine.plants import Plant, canonical_form, gantry_axis, gantry_tf


def _response(plant: Plant, z: complex) -> np.ndarray:
    return plant.c @ np.linalg.solve(z * np.eye(plant.n) - plant.a, plant.b) + plant.d


def test_gantry_axis_is_the_seed_model() -> None:
    plant = gantry_axis()
    assert (plant.n, plant.m, plant.p, plant.dt) == (7, 1, 1, 0.01)
    assert np.allclose(plant.d, 0.0) and abs((plant.c @ plant.b)[0, 0]) > 0  # D = 0, CB != 0
    poles = np.sort_complex(np.linalg.eigvals(plant.a))
    want = np.sort_complex(
        np.concatenate(
            [[1.0], *(np.roots(q) for q in ([1, 0.1141, 0.2479], [1, -1.247, 0.7866], [1, -0.2767, 0.8075]))]
        )
    )
    np.testing.assert_allclose(poles, want, atol=1e-9)
    z = np.exp(0.3j)
    num = (
        0.00029625
        * np.polyval([1, -0.1162, 0.1911], z)
        * np.polyval([1, -0.9333, 0.9225], z)
        * np.polyval([1, 0.0619, 0.8731], z)
    )
    den = np.polyval(np.poly(want), z)
    assert _response(plant, z)[0, 0] == pytest.approx(num / den, rel=1e-9)


def test_a_transfer_function_is_realised_as_scipy_realises_it_to_the_bit() -> None:
    """Every stored run of a transfer-function plant (the gantry's included) was designed on scipy's tf2ss
    realisation: the engine's own gives the same matrices exactly, for orders 0-7, leading zeros, a den[0] other
    than 1 and a zero numerator."""
    rng = np.random.default_rng(7)
    cases = [gantry_tf(), ([3.0], [2.0]), ([0.0, 0.0, 1.0], [2.0, 3.0, 1.0]), ([0.0, 0.0], [1.0, -0.5])]
    for _ in range(400):
        den = rng.normal(size=rng.integers(1, 9)) * 10 ** rng.uniform(-3, 3)
        num = rng.normal(size=rng.integers(1, den.size + 1)) * 10 ** rng.uniform(-5, 3)
        num[0] = 0.0 if rng.random() < 0.2 else num[0]
        cases.append((num, den))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", signal.BadCoefficients)  # scipy's warning on a leading zero of num
        for num, den in cases:
            for ours, scipys in zip(canonical_form(num, den), signal.tf2ss(num, den), strict=True):
                assert ours.shape == scipys.shape and np.array_equal(ours, scipys), (num, den)


def test_continuous_zpk_is_discretised_by_zero_order_hold() -> None:
    """Checked against python-control's own ZOH of the same transfer function."""
    dt = 0.01
    plant = Plant.from_zpk_continuous([-20.0], [0.0, -5.0, -50.0], 400.0, dt)
    ref = control.sample_system(control.zpk([-20.0], [0.0, -5.0, -50.0], 400.0), dt, method="zoh")
    for w in (0.1, 1.0, 2.5):
        z = np.exp(1j * w)
        assert _response(plant, z)[0, 0] == pytest.approx(complex(ref(z)), rel=1e-8)


def test_complex_poles_in_a_spec_as_pairs() -> None:
    spec = {
        "scheme": {"mode": "ilc", "models": 1, "error_path": "previous"},
        "trials": 3,
        "plant": {"zeros": [], "poles": [[-2.0, 6.0], [-2.0, -6.0]], "gain": 40.0, "dt": 0.01},
    }
    result = run(spec)
    assert result.axes["x"].y.shape == (3, 200, 1) and np.all(np.isfinite(result.mse))


def test_state_space_shapes_are_checked_with_the_matrix_named() -> None:
    with pytest.raises(ValueError, match="matrix C has the wrong number of columns; expected 2 instead of 3"):
        Plant(np.eye(2), np.ones((2, 1)), np.ones((1, 3)), np.zeros((1, 1)), dt=0.01)


def test_q2_weighs_the_states_of_the_form_a_plant_is_entered_in() -> None:
    """What docs/api.md states (issue 27, defect 5): 400/(s(s + 20)) as zeros/poles/gain is realised in its continuous
    canonical form and sampled, as a python-control system by tf2ss of the sampled transfer function, exactly as its
    num/den would be; the Markov parameters agree, the designs do not (ILC-2's final MSE 8e10 times apart)."""
    from scipy import signal

    from ilcrc.engine.lifted import lifted_plant
    from ilcrc.engine.problem import resolve
    from ilcrc.engine.spec import RunSpec

    system = control.zpk([], [0.0, -20.0], 400.0)
    sampled = control.sample_system(system, 0.01, "zoh")
    forms = {
        "zpk": {"zeros": [], "poles": [0.0, -20.0], "gain": 400.0, "dt": 0.01},
        "system": {"system": system, "dt": 0.01},
        "tf": {"num": np.ravel(sampled.num[0][0]).tolist(), "den": np.ravel(sampled.den[0][0]).tolist(), "dt": 0.01},
    }
    scheme = {"mode": "ilc", "models": 2, "error_path": "current"}
    plants = {
        k: resolve(RunSpec.model_validate({"scheme": scheme, "plant": v})).axes[0].plant for k, v in forms.items()
    }
    a, b, c, d = signal.tf2ss([400.0], [1.0, 20.0, 0.0])
    zoh = signal.cont2discrete((a, b, c, d), 0.01, method="zoh")
    np.testing.assert_array_equal(plants["zpk"].a, zoh[0])
    np.testing.assert_array_equal(plants["system"].a, plants["tf"].a)
    markov = {k: lifted_plant(p, 200) for k, p in plants.items()}
    np.testing.assert_allclose(markov["zpk"], markov["system"], rtol=0, atol=1e-12 * np.abs(markov["zpk"]).max())
    final = {k: run({"scheme": scheme, "axes": {"y": {"plant": forms[k]}}, "trials": 200}).mse[-1] for k in forms}
    assert final["system"] == final["tf"]
    assert final["zpk"] > 1e9 * final["system"]
