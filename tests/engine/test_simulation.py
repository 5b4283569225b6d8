"""The engine's lifted simulation against the independent time-stepped loop (reference_sim.py)."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import design_axes, run
from ilcrc.engine.closed_loop import close_loop
from ilcrc.engine.delay_lines import delay_line_map
from ilcrc.engine.plants import Plant
from ilcrc.engine.simulate import loop_map

from .cases import SCHEMES, coupled_mimo, plant_spec, scheme_id
from .reference_sim import simulate

TOL = 1e-9


def _compare(spec: dict) -> None:
    result = run(spec)
    for problem, des in design_axes(spec):
        axis = result.axes[problem.name]
        trials = spec["trials"]
        rng = np.random.default_rng([problem.noise_seed, "xyz".index(problem.name)])
        noise = problem.noise_std * rng.standard_normal((trials, problem.n_samples, problem.plant.m))
        ref = simulate(des, problem.true_plant, problem.reference, problem.disturbance, noise, trials)
        for name in ("y", "u", "e"):
            got, want = getattr(axis, name), ref[name]
            scale = np.max(np.abs(want))
            assert np.max(np.abs(got - want)) <= TOL * scale, (problem.name, name)


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_gantry_axis_agrees_with_time_stepped_loop(scheme: dict) -> None:
    _compare({"scheme": scheme, "trials": 4, "axes": {"y": {}}})


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_mimo_with_noise_disturbance_and_mismatch_agrees(scheme: dict) -> None:
    """A coupled 2x2 plant with D != 0, measurement noise, a repeating disturbance and a true plant
    that differs from the design model: every path of the closed loop is exercised."""
    n = 16
    t = np.arange(n) / n
    reference = np.column_stack([np.sin(np.pi * t) ** 2, 0.5 * np.sin(2 * np.pi * t)]).tolist()
    _compare(
        {
            "scheme": scheme,
            "trials": 6,
            "plant": plant_spec(coupled_mimo(feedthrough=True)),
            "reference": reference,
            "weights": {"q1": 2.0, "q2": 0.5, "r": 1.0},
            "noise": {"std": 1e-3, "seed": 7},
            "disturbance": {"amplitude": 0.05, "harmonic": 2},
            "true_plant": {"gain": 1.1, "pole_scale": -0.02},
        }
    )


def test_rc_is_one_continuous_signal_and_ilc_resets() -> None:
    """RC carries the plant state across periods; ILC starts every trial from x = 0."""
    n = 20
    plant = Plant.from_tf([0.5], [1.0, -0.9], dt=0.01)
    reference = np.sin(np.pi * np.arange(n) / n).tolist()
    for mode, models in (("ilc", 2), ("rc", 2)):
        spec = {
            "scheme": {"mode": mode, "models": models, "error_path": "current"},
            "trials": 3,
            "plant": {"num": [0.5], "den": [1.0, -0.9], "dt": 0.01},
            "reference": reference,
        }
        axis = run(spec).axes["x"]
        # y(0) = C x(0) with D = 0: zero after a reset (to the FFT's rounding), the previous period's
        # end state otherwise
        scale = np.max(np.abs(axis.y))
        if mode == "ilc":
            assert np.max(np.abs(axis.y[:, 0, 0])) <= 1e-14 * scale
        else:
            assert np.all(np.abs(axis.y[1:, 0, 0]) > 1e-3 * scale)
    assert plant.n == 1


def test_noise_is_reproducible_from_the_seed() -> None:
    spec = {"scheme": SCHEMES[0], "trials": 3, "noise": {"std": 1e-4, "seed": 3}, "axes": {"x": {}}}
    a, b = run(spec), run(spec)
    np.testing.assert_array_equal(a.mse, b.mse)
    other = run({**spec, "noise": {"std": 1e-4, "seed": 4}})
    assert not np.array_equal(a.mse, other.mse)


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_delay_line_and_dense_lifted_maps_agree(scheme: dict) -> None:
    """run() simulates with the delay-line map; the dense lifted map (which the trial-map analysis uses)
    must give the same trials, noise included."""
    spec = {
        "scheme": scheme,
        "trials": 3,
        "samples": 40,
        "noise": {"std": 1e-3, "seed": 2},
        "true_plant": {"gain": 1.2, "pole_scale": 0.0},
        "axes": {"z": {}},
    }
    ((problem, des),) = design_axes(spec)
    loop = close_loop(problem.true_plant, des.controller)
    ilc = scheme["mode"] == "ilc"
    fast = delay_line_map(loop, problem.n_samples, ilc=ilc)
    dense = loop_map(loop, problem.n_samples, ilc=ilc, noise=True)
    np.testing.assert_array_equal(fast.carried, dense.carried)
    exogenous = np.hstack([problem.reference, problem.disturbance])
    s_fast = s_dense = np.zeros(dense.carried.size)
    noise = 1e-3 * np.random.default_rng(5).standard_normal((3, problem.n_samples, problem.plant.m))
    for k in range(3):
        out_fast, s_fast = fast.with_input(exogenous).advance(s_fast, noise[k])
        out_dense, s_dense = dense.with_input(exogenous).advance(s_dense, noise[k])
        assert np.max(np.abs(out_fast - out_dense)) <= TOL * np.max(np.abs(out_dense))
        assert np.max(np.abs(s_fast - s_dense)) <= TOL * np.max(np.abs(s_dense))
    assert run(spec).axes["z"].design["simulation"] == "delay-lines"
