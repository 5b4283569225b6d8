"""The simulation's blocks of trials (delay_lines.DelayLineTrial.trials: the carried state advanced by FFTs or
by the dense trial map, the outputs in one batch) against the route it replaced, one trial at a time through
the dense lifted map of `simulate.loop_map`, and a rig run against a plain per-sample loop; all to 1e-10."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from ilcrc.engine import design_axes, run
from ilcrc.engine.closed_loop import close_loop
from ilcrc.engine.delay_lines import DENSE_BELOW
from ilcrc.engine.errors import SimulationError
from ilcrc.engine.run import _BLOCK_SAMPLES
from ilcrc.engine.simulate import loop_map
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, scheme_id

TOL = 1e-10
LAB = {
    "noise": {"std": 1e-4, "seed": 3},
    "disturbance": {"amplitude": 0.05, "harmonic": 2},
    "true_plant": {"gain": 1.1, "pole_scale": -0.02},
}


def _one_trial_at_a_time(spec: dict) -> dict[str, np.ndarray]:
    """[y, u, e] of every axis, trial by trial through the dense lifted map (the previous route)."""
    out = {}
    for problem, des in design_axes(spec):
        loop = close_loop(problem.true_plant, des.controller)
        lmap = loop_map(loop, problem.n_samples, ilc=spec["scheme"]["mode"] == "ilc", noise=True)
        tmap = lmap.with_input(np.hstack([problem.reference, problem.disturbance]))
        rng = np.random.default_rng([problem.noise_seed, "xyz".index(problem.name)])
        noise = problem.noise_std * rng.standard_normal((spec["trials"], problem.n_samples, problem.plant.m))
        state, trials = np.zeros(lmap.carried.size), []
        for k in range(spec["trials"]):
            trial, state = tmap.advance(state, noise[k])
            trials.append(trial)
        out[problem.name] = np.array(trials)
    return out


def _assert_close(got: np.ndarray, want: np.ndarray) -> None:
    """Each of y, u, e (the last axis) within TOL of its own largest value."""
    for part in range(want.shape[2]):
        scale = np.max(np.abs(want[..., part]))
        assert np.max(np.abs(got[..., part] - want[..., part])) <= TOL * scale, part


def _carried(spec: dict) -> int:
    ((problem, des),) = design_axes({**spec, "axes": {"x": {}}})
    loop = close_loop(problem.true_plant, des.controller)
    return int(np.sum(~loop.reset)) if spec["scheme"]["mode"] == "ilc" else loop.order


@pytest.mark.parametrize("route", ["dense", "fft"])
@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_blocks_of_trials_are_the_trials_one_at_a_time(scheme: dict, route: str) -> None:
    """Three axes with noise, a repeating disturbance and a mismatched plant, 12 trials: run()'s signals
    are those of the dense lifted map stepped one trial at a time, below DENSE_BELOW carried states (the
    dense trial map) and above it (the FFTs)."""
    samples = 40 if route == "dense" else 320 // scheme["models"]
    spec = {"scheme": scheme, "trials": 12, "samples": samples, **LAB}
    assert (_carried(spec) < DENSE_BELOW) == (route == "dense")
    result = run(spec)
    for name, want in _one_trial_at_a_time(spec).items():
        axis = result.axes[name]
        assert axis.design["simulation"] == "delay-lines"
        _assert_close(np.concatenate([axis.y, axis.u, axis.e], axis=2), want)


@pytest.mark.parametrize("lab", [{}, LAB], ids=["plain", "lab"])
@pytest.mark.parametrize("scheme", [s for s in SCHEMES if s["models"] == 2], ids=scheme_id)
def test_an_axis_gives_the_same_digits_beside_the_other_axes_as_alone(scheme: dict, lab: dict) -> None:
    """The three axes' delay-line maps step together, a row each (`delay_lines.trials_together`): each axis's
    y, u, e are bit for bit those of a run of that axis alone, with noise, a disturbance and a mismatched
    plant or without; x with a true plant of its own (so a trial map of its own), y and z sharing the run's."""
    axes = {"x": {"true_plant": {"gain": 1.2, "pole_scale": 0.01}}, "y": {}, "z": {}}
    spec = {"scheme": scheme, "trials": 6, "axes": axes, **lab}
    together = run(spec)
    for name in ("x", "y", "z"):
        alone = run({**spec, "axes": {name: axes[name]}}).axes[name]
        for signal_name in ("y", "u", "e"):
            assert np.array_equal(getattr(together.axes[name], signal_name), getattr(alone, signal_name)), name


def test_trials_continue_across_blocks() -> None:
    """At N = 320 a block holds 156 trials (_BLOCK_SAMPLES): 160 RC periods are two blocks, and the second
    starts from the first's carried state, as one continuous run."""
    spec = {"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "trials": 160, "samples": 320}
    spec |= {"axes": {"x": {}}, "noise": LAB["noise"]}
    assert spec["trials"] > _BLOCK_SAMPLES // spec["samples"]
    axis = run(spec).axes["x"]
    want = _one_trial_at_a_time(spec)["x"]
    _assert_close(np.concatenate([axis.y, axis.u, axis.e], axis=2), want)


@pytest.mark.parametrize(
    ("scheme", "samples", "true_plant"),
    [
        ({"mode": "ilc", "models": 2, "error_path": "current"}, 40, {"gain": 1.0, "pole_scale": 0.5}),
        ({"mode": "rc", "models": 2, "error_path": "current"}, 160, {"gain": 20.0, "pole_scale": 0.0}),
    ],
    ids=["ilc-dense", "rc-fft"],
)
def test_a_diverging_run_names_the_trial_the_previous_route_named(scheme: dict, samples: int, true_plant: dict) -> None:
    """A true plant far from the design model makes the loop diverge; the error names the axis and the
    first trial whose carried state passed 1e150, the trial at which the one-trial-at-a-time route stops."""
    spec = {"scheme": scheme, "trials": 400, "samples": samples, "axes": {"x": {}}, "true_plant": true_plant}
    ((problem, des),) = design_axes(spec)
    loop = close_loop(problem.true_plant, des.controller)
    lmap = loop_map(loop, samples, ilc=scheme["mode"] == "ilc", noise=False)
    tmap = lmap.with_input(np.hstack([problem.reference, problem.disturbance]))
    state = np.zeros(lmap.carried.size)
    with pytest.raises(SimulationError) as previous:
        for k in range(spec["trials"]):  # noqa: B007 (k names the trial that raised)
            _, state = tmap.advance(state)
    with pytest.raises(SimulationError) as blocks:
        run(spec)
    assert blocks.value.field == "axes.x"
    assert blocks.value.message == f"trial {k + 1}: {previous.value.message}"
    assert 1 < k < spec["trials"] - 1


RIG = {"delay": {"samples": 2}, "resonance": {"frequency_hz": 30.0, "damping": 0.1}}
SWAY = {"amplitude": 2.0, "harmonic": 5}


def _plain_rig(spec: dict) -> dict[str, np.ndarray]:
    """e (trials, N) of each axis from a plain per-sample loop: the Stepper, a z^-d register, a ZOH
    resonance, the true plant and a repeating input disturbance; ILC resets all but the controller's lines."""
    out = {}
    for problem, des in design_axes(spec):
        plant, dt = problem.true_plant, problem.plant.dt
        w, zeta = 2 * np.pi * RIG["resonance"]["frequency_hz"], RIG["resonance"]["damping"]
        ar, br, cr, _, _ = signal.cont2discrete(signal.tf2ss([w * w], [1, 2 * zeta * w, w * w]), dt)
        stepper, ilc = Stepper(des), des.scheme.mode == "ilc"
        x, xr, register = np.zeros(plant.n), np.zeros(ar.shape[0]), [0.0] * RIG["delay"]["samples"]
        e = np.empty((spec["trials"], problem.n_samples))
        for k in range(spec["trials"]):
            for i in range(problem.n_samples):
                e[k, i] = problem.reference[i, 0] - float(plant.c[0] @ x)
                register.append(float(stepper.step(e[k, i : i + 1])[0]))
                sway = SWAY["amplitude"] * np.sin(2 * np.pi * SWAY["harmonic"] * i / problem.n_samples)
                x = plant.a @ x + plant.b[:, 0] * float(cr[0] @ xr)
                xr = ar @ xr + br[:, 0] * (register.pop(0) + sway)
            if ilc:
                stepper.end_trial()
                x, xr, register = np.zeros(plant.n), np.zeros(ar.shape[0]), [0.0] * len(register)
        out[problem.name] = e
    return out


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_a_rig_run_through_the_trial_maps_is_the_plain_loop(scheme: dict) -> None:
    """A delay and a resonance (the rig's linear effects, simulated by the rig loop's trial map) with a
    repeating disturbance, 4 trials: e is the plain loop's to 1e-10 of its size."""
    spec = {"scheme": scheme, "trials": 4, "axes": {"y": {}}, "rig": RIG, "disturbance": SWAY}
    result = run(spec)
    assert result.axes["y"].design["simulation"] == "rig, delay-lines"
    for name, e in _plain_rig(spec).items():
        assert np.max(np.abs(result.axes[name].e[..., 0] - e)) <= TOL * np.max(np.abs(e)), name
