"""python-control in and out (`engine/python_control.py`): a system as a spec's plant gives the run a typed
spec would, and python-control's own simulation of a design's closed loop reproduces the engine's trial 1."""

from __future__ import annotations

import control
import numpy as np
import pytest
from pydantic import ValidationError
from scipy import signal

from ilcrc.engine import closed_loop_ss, controller_ss, design_axes, run

ILC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 4}
TF = {"num": [1.0, 0.5], "den": [1.0, -1.2, 0.5], "dt": 0.01}
MIMO = {
    "a": [[0.9, 0.1], [0.0, 0.8]],
    "b": [[1.0, 0.0], [0.2, 1.0]],
    "c": [[1.0, 0.0], [0.3, 1.0]],
    "d": [[0.0, 0.0], [0.0, 0.0]],
    "dt": 0.02,
}
SCHEMES = [
    ("ilc", 2, "current"),
    ("ilc", 2, "previous"),
    ("ilc", 1, "current"),
    ("ilc", 1, "previous"),
    ("rc", 2, "current"),
    ("rc", 2, "previous"),
    ("rc", 1, "current"),
]


def _scheme(mode: str, models: int, error_path: str) -> dict:
    return {"mode": mode, "models": models, "error_path": error_path}


def test_a_control_tf_plant_is_the_typed_num_den_bit_for_bit() -> None:
    typed = run({**ILC, "plant": TF})
    given = run({**ILC, "plant": control.tf(TF["num"], TF["den"], TF["dt"])})
    assert given.spec == typed.spec  # the record is what the user could have typed
    for name in typed.axes:
        for signal_name in ("y", "u", "e"):
            assert np.array_equal(getattr(given.axes[name], signal_name), getattr(typed.axes[name], signal_name))


def test_a_mimo_state_space_plant_keeps_its_channels_on_every_axis_it_is_given() -> None:
    system = control.ss(MIMO["a"], MIMO["b"], MIMO["c"], MIMO["d"], MIMO["dt"])
    base = {"scheme": _scheme("rc", 2, "current"), "trials": 3, "samples": 20}  # MIMO designs are the slow ones
    typed = run({**base, "axes": {"x": {"plant": MIMO}, "z": {"plant": MIMO}}})
    given = run({**base, "axes": {"x": {"plant": system}, "z": {"plant": {"system": system}}}})
    assert given.spec == typed.spec
    assert given.spec["axes"]["x"]["plant"]["b"] == MIMO["b"]
    assert np.array_equal(given.axes["z"].e, typed.axes["z"].e)


def test_a_continuous_system_is_sampled_by_zero_order_hold_at_the_given_dt() -> None:
    a, b, c, d = [[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]]
    spec = run({**ILC, "trials": 1, "plant": {"system": control.ss(a, b, c, d), "dt": 0.01}}).spec
    ad, bd, cd, dd, _ = signal.cont2discrete((np.array(a), np.array(b), np.array(c), np.array(d)), 0.01, "zoh")
    got = spec["plant"]
    assert got["dt"] == 0.01
    np.testing.assert_allclose(got["a"], ad, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got["b"], bd, rtol=0, atol=1e-12)
    assert got["c"] == cd.tolist() and got["d"] == dd.tolist()
    tf_spec = run({**ILC, "trials": 1, "plant": {"system": control.tf([4.0], [1.0, 0.4, 4.0]), "dt": 0.01}}).spec
    num, den, _ = signal.cont2discrete(([4.0], [1.0, 0.4, 4.0]), 0.01, "zoh")
    np.testing.assert_allclose(np.trim_zeros(tf_spec["plant"]["num"], "f"), np.trim_zeros(num.ravel(), "f"), atol=1e-14)
    np.testing.assert_allclose(tf_spec["plant"]["den"], den, atol=1e-13)


@pytest.mark.parametrize(
    "plant, where, reason",
    [
        ({"plant": control.tf([1.0], [1.0, 1.0])}, "plant", "continuous python-control system needs a sample time"),
        ({"axes": {"y": {"plant": control.tf([1.0], [1.0, 1.0])}}}, "axes.y.plant", "needs a sample time"),
        ({"plant": {"system": control.tf([1.0], [1.0, -0.5], 0.01), "dt": 0.02}}, "plant", "differs"),
        ({"plant": control.tf([1.0], [1.0, -0.5], True)}, "plant", "has no sample time"),
        ({"plant": {"system": control.tf([1.0], [1.0, -0.5], 0.01), "num": [1.0]}}, "plant", "only system and dt"),
        ({"plant": {"system": "1/(z - 0.5)", "dt": 0.01}}, "plant", "control.TransferFunction or"),
        ({"plant": {"system": control.tf([1.0], [1.0, 1.0]), "dt": -0.01}}, "plant", "positive, finite"),
        ({"plant": {"system": control.tf([1.0], [1.0, 1.0]), "dt": "0.01"}}, "plant", "positive, finite"),
        ({"plant": {"system": control.tf([1.0], [1.0, 1.0]), "dt": float("nan")}}, "plant", "positive, finite"),
        (
            {"plant": control.tf([[[1.0], [1.0]], [[1.0], [2.0]]], [[[1.0, 0.1]] * 2] * 2, 0.01)},
            "plant",
            "as a StateSpace",
        ),
    ],
)
def test_a_system_the_spec_cannot_take_is_refused_under_its_field(plant: dict, where: str, reason: str) -> None:
    with pytest.raises(ValidationError) as info:
        run({**ILC, **plant})
    errors = info.value.errors()
    assert [".".join(map(str, e["loc"])) for e in errors] == [where]
    assert reason in errors[0]["msg"]


@pytest.mark.parametrize("scheme", SCHEMES, ids=lambda s: "-".join(map(str, s)))
def test_python_controls_simulation_of_the_closed_loop_is_the_engines_first_trial(scheme: tuple) -> None:
    """forced_response with [r; d] as input from z = 0 (ILC's trial 1 starts from the zero state; RC's
    first period is the start of its one continuous signal) against the engine's delay-line simulation."""
    spec = {
        "scheme": _scheme(*scheme),
        "trials": 2,
        "plant": control.tf(TF["num"], TF["den"], TF["dt"]),
        "samples": 60,
        "disturbance": {"amplitude": 0.1, "harmonic": 2},
    }
    ((problem, design),) = design_axes(spec)
    axis = run(spec).axes["x"]
    loop = closed_loop_ss(design)
    assert loop.input_labels == ["r", "d"] and loop.output_labels == ["y", "u", "e"]
    n = problem.n_samples
    w = np.hstack([problem.reference, problem.disturbance]).T
    response = control.forced_response(loop, np.arange(n) * TF["dt"], w, X0=np.zeros(loop.nstates))
    engine = np.hstack([axis.y[0], axis.u[0], axis.e[0]]).T
    assert np.max(np.abs(response.outputs - engine)) < 1e-9


def test_the_closed_loop_with_the_true_plant_is_the_first_trial_of_a_mismatched_run() -> None:
    spec = {**ILC, "trials": 1, "plant": TF, "samples": 60, "true_plant": {"gain": 1.3, "pole_scale": -0.02}}
    ((problem, design),) = design_axes(spec)
    axis = run(spec).axes["x"]
    w = np.hstack([problem.reference, problem.disturbance]).T
    t = np.arange(problem.n_samples) * TF["dt"]
    engine = np.hstack([axis.y[0], axis.u[0], axis.e[0]]).T
    loop = closed_loop_ss(design, problem.true_plant)
    assert np.max(np.abs(control.forced_response(loop, t, w, X0=0).outputs - engine)) < 1e-9
    # the same true plant as a python-control system (A scaled by 0.98, C and D by 1.3 in tf2ss's coordinates)
    a, b, c, d = signal.tf2ss(TF["num"], TF["den"])
    system = control.ss(0.98 * a, b, 1.3 * c, 1.3 * d, TF["dt"])
    again = control.forced_response(closed_loop_ss(design, system), t, w, X0=0).outputs
    assert np.max(np.abs(again - engine)) < 1e-9
    with pytest.raises(ValueError, match="sample time"):
        closed_loop_ss(design, control.ss(a, b, c, d, 0.02))


def test_the_closed_loops_poles_are_the_designs_separated_spectrum() -> None:
    """poles of closed_loop_ss (python-control's eig) against Design.eigs (feedback and estimator parts)."""
    ((_, design),) = design_axes({**ILC, "plant": TF, "samples": 30})
    poles, eigs = control.poles(closed_loop_ss(design)), design.eigs
    assert poles.shape == eigs.shape
    gap = np.abs(poles[:, None] - eigs[None, :])
    assert gap.min(axis=1).max() < 1e-7 and gap.min(axis=0).max() < 1e-7  # each set within 1e-7 of the other
    ctrl = controller_ss(design)
    assert (ctrl.ninputs, ctrl.noutputs, ctrl.nstates, ctrl.dt) == (1, 1, design.controller.a.shape[0], 0.01)
