"""The per-sample controller reproduces the simulation's u when fed the simulation's e."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import SpecError, design_axes, run
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, coupled_mimo, plant_spec, scheme_id


def _replay(spec: dict) -> None:
    """Feed the simulated e into a Stepper and, alongside, into the dense Design.controller:
    the Stepper's u must be the simulated u, its state the dense controller's state."""
    result = run(spec)
    for problem, des in design_axes(spec):
        axis = result.axes[problem.name]
        ctrl = des.controller
        stepper = Stepper(des)
        dense = np.zeros(ctrl.a.shape[0])
        u = np.empty_like(axis.u)
        for k in range(axis.e.shape[0]):
            for i in range(axis.e.shape[1]):
                u[k, i] = stepper.step(axis.e[k, i])
                dense = ctrl.a @ dense + ctrl.b @ axis.e[k, i]
            stepper.end_trial()
            if des.scheme.mode == "ilc":
                dense[ctrl.reset] = 0.0
        assert np.max(np.abs(u - axis.u)) <= 1e-9 * np.max(np.abs(axis.u)), problem.name
        assert np.max(np.abs(stepper.state - dense)) <= 1e-9 * np.max(np.abs(dense)), problem.name


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_step_reproduces_the_simulated_input(scheme: dict) -> None:
    _replay({"scheme": scheme, "trials": 5, "axes": {"y": {}}, "noise": {"std": 1e-4, "seed": 2}})


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_step_reproduces_a_coupled_mimo_loop_with_disturbance_and_mismatch(scheme: dict) -> None:
    """2x2 with D != 0: every gain block of every structure (several channels per delay line) is used."""
    n = 16
    t = np.arange(n) / n
    _replay(
        {
            "scheme": scheme,
            "trials": 6,
            "plant": plant_spec(coupled_mimo(feedthrough=True)),
            "reference": np.column_stack([np.sin(np.pi * t) ** 2, 0.5 * np.sin(2 * np.pi * t)]).tolist(),
            "weights": {"q1": 2.0, "q2": 0.5, "r": 1.0},
            "noise": {"std": 1e-3, "seed": 7},
            "disturbance": {"amplitude": 0.05, "harmonic": 2},
            "true_plant": {"gain": 1.1, "pole_scale": -0.02},
        }
    )


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_step_reproduces_a_band_limited_model(scheme: dict) -> None:
    """No delay line to keep as a ring: the small controller (H = 6, 13 states per channel) is stepped densely."""
    _replay({"scheme": scheme, "trials": 4, "internal_model": {"harmonics": 6}, "axes": {"z": {}}})


def test_a_restored_snapshot_steps_as_the_state_it_was_taken_from() -> None:
    """What a rig bridge does with a trial the rig abandons: snapshot at its start, step on, restore."""
    ((problem, des),) = design_axes({"scheme": SCHEMES[0], "samples": 30, "axes": {"x": {}}})
    fresh, used = Stepper(des), Stepper(des)
    saved = used.snapshot()
    for i in range(17):
        used.step(np.array([0.01 * i]))
    used.restore(saved)
    for i in range(30):
        e = problem.reference[i] * 0.5
        np.testing.assert_array_equal(used.step(e), fresh.step(e))
    np.testing.assert_array_equal(used.state, fresh.state)


@pytest.mark.parametrize("bad", [np.array([np.nan]), np.array([np.inf]), np.zeros(2), np.zeros((1, 1)), "0.1", None])
def test_an_error_sample_that_is_not_m_finite_numbers_is_refused_and_changes_nothing(bad: object) -> None:
    """A rig's dropped reading (NaN) would stay in the internal models' memory for good; a wrong shape raised
    numpy's ValueError. Both are a SpecError under "e", the state as it was; a list of m numbers is fine."""
    ((_, des),) = design_axes({"scheme": SCHEMES[0], "axes": {"x": {}}, "samples": 20})
    stepper, twin = Stepper(des), Stepper(des)
    for e in (0.1, -0.2, 0.3):
        stepper.step(np.array([e]))
        twin.step([e])
    before = stepper.state
    with pytest.raises(SpecError) as info:
        stepper.step(bad)
    assert info.value.field == "e" and info.value.message
    np.testing.assert_array_equal(stepper.state, before)
    np.testing.assert_array_equal(stepper.step(np.array([0.4])), twin.step([0.4]))
