"""Rig effects (issue 18): the rig simulation against the linear one and against a plain per-sample loop of
the Stepper and the plant, each effect's physics, and the refusals that name the field."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError
from scipy import signal

from ilcrc.engine import catalog, design_axes, error_spectrum, run
from ilcrc.engine.errors import SpecError
from ilcrc.engine.rig.effects import EFFECTS, RigSpec
from ilcrc.engine.run import check_spec
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, scheme_id

ALL = {
    "random_disturbance": {},
    "reset_error": {},
    "friction": {},
    "saturation": {},
    "rate_limit": {},
    "quantisation": {},
    "delay": {},
    "resonance": {},
    "coloured_noise": {},
}
LAB = {"true_plant": {"gain": 1.3, "pole_scale": 0.0}, "noise": {"std": 1e-5, "seed": 1}}


def _signals(result) -> np.ndarray:
    return np.concatenate([np.concatenate([a.y, a.u, a.e], axis=2) for a in result.axes.values()], axis=2)


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_with_every_effect_off_the_stepped_rig_is_the_linear_simulation(scheme: dict) -> None:
    """A drive limit no signal reaches steps every sample through the compiled kernel and adds nothing: the
    three axes' y, u, e are those of the linear (delay-line) simulation to 1e-10, with noise and model error."""
    spec = {"scheme": scheme, "trials": 40, **LAB}
    linear = run(spec)
    stepped = run({**spec, "rig": {"saturation": {"limit": 1e9}, "rate_limit": {"rate": 1e12}}})
    assert {a.design["simulation"] for a in stepped.axes.values()} == {"rig, stepped"}
    assert {a.design["simulation"] for a in linear.axes.values()} == {"delay-lines"}
    assert np.max(np.abs(_signals(stepped) - _signals(linear))) <= 1e-10


def _plain(spec: dict, trials: int) -> dict[str, np.ndarray]:
    """A plain per-sample loop, sharing nothing with engine/rig: the Stepper, a z^-d register, the drive's rate
    limit and clip, friction from the backward difference of y, a ZOH resonance and the true plant, the
    encoder's rounding. Returns e per axis (trials, N)."""
    rig = spec["rig"]
    out = {}
    for problem, des in design_axes(spec):
        plant, dt = problem.true_plant, problem.plant.dt
        w = 2 * np.pi * rig["resonance"]["frequency_hz"]
        zeta = rig["resonance"]["damping"]
        ar, br, cr, _, _ = signal.cont2discrete(signal.tf2ss([w * w], [1, 2 * zeta * w, w * w]), dt)
        stepper, ilc = Stepper(des), des.scheme.mode == "ilc"
        x, xr = np.zeros(plant.n), np.zeros(ar.shape[0])
        register = [0.0] * rig["delay"]["samples"]
        u_last = y_last = 0.0
        q, limit, rate = rig["quantisation"]["step"], rig["saturation"]["limit"], rig["rate_limit"]["rate"] * dt
        fc, fv = rig["friction"]["coulomb"], rig["friction"]["viscous"]
        e = np.empty((trials, problem.n_samples))
        for k in range(trials):
            for i in range(problem.n_samples):
                y = float(plant.c[0] @ x)
                if ilc and i == 0:
                    y_last = y
                e[k, i] = problem.reference[i, 0] - q * round(y / q)
                u = float(stepper.step(np.array([e[k, i]]))[0])
                register.append(u)
                u_pre = register.pop(0)
                u_a = min(max(min(max(u_pre, u_last - rate), u_last + rate), -limit), limit)
                v = (y - y_last) / dt
                sway = SWAY["amplitude"] * np.sin(2 * np.pi * SWAY["harmonic"] * i / problem.n_samples)
                u_in = u_a - (fc * np.sign(v) * (abs(v) > 1e-9) + fv * v) + sway  # at rest below 1e-9 m/s
                x = plant.a @ x + plant.b[:, 0] * float(cr[0] @ xr)
                xr = ar @ xr + br[:, 0] * u_in
                u_last, y_last = u_a, y
            if ilc:
                stepper.end_trial()
                x, xr, register, u_last = np.zeros(plant.n), np.zeros(ar.shape[0]), [0.0] * len(register), 0.0
        out[problem.name] = e
    return out


BITING = {
    "friction": {"coulomb": 0.3, "viscous": 2.0},
    "saturation": {"limit": 4.6},
    "rate_limit": {"rate": 25.0},
    "quantisation": {"step": 2e-5},
    "delay": {"samples": 2},
    "resonance": {"frequency_hz": 30.0, "damping": 0.1},
}
"""The deterministic effects with limits close to what the Y reference needs (4.49, 21 per s)."""
SWAY = {"amplitude": 2.0, "harmonic": 5}


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_the_rig_simulation_is_a_plain_per_sample_loop(scheme: dict) -> None:
    """Friction, saturation, rate limit, quantisation, delay and resonance together, and a repeating input
    disturbance: the rig simulation's e is the plain loop's to 1e-9 of its size."""
    spec = {"scheme": scheme, "trials": 3, "axes": {"y": {}, "z": {}}, "rig": BITING, "disturbance": SWAY}
    result = run(spec)
    for name, e in _plain(spec, 3).items():
        assert np.max(np.abs(result.axes[name].e[..., 0] - e)) <= 1e-9 * np.max(np.abs(e)), name


ILC = {"mode": "ilc", "models": 2, "error_path": "current"}
RC = {"mode": "rc", "models": 2, "error_path": "previous"}


def test_the_plain_loop_comparison_has_the_drive_limits_biting() -> None:
    result = run({"scheme": ILC, "trials": 3, "axes": {"y": {}}, "rig": BITING, "disturbance": SWAY})
    axis = result.axes["y"]
    assert axis.rig is not None
    assert np.max(np.abs(axis.rig["applied"][:, 2:] - axis.u[:, :-2])) > 0.5  # what the drive gave is not u


def test_saturation_bounds_the_drive_and_the_summary_says_how_much() -> None:
    scheme = {"mode": "ilc", "models": 1, "error_path": "current"}
    spec = {
        "scheme": scheme,
        "trials": 5,
        "axes": {"y": {}},
        "rig": {"saturation": {"limit": 4.6}},
        "disturbance": SWAY,
    }
    result = run(spec)
    rig = result.axes["y"].rig
    assert rig is not None
    assert np.max(np.abs(rig["applied"])) <= 4.6
    assert np.max(np.abs(result.axes["y"].u)) > 4.6  # the controller asked for more
    assert result.summary()["saturated_fraction"] == pytest.approx(rig["saturated"].max())


def test_a_run_that_saturates_most_of_a_trial_says_so() -> None:
    """All effects on RC with two models drive the Y axis into its limit for most of a period."""
    result = run({"scheme": RC, "trials": 200, "axes": {"y": {}}, "rig": ALL})
    assert result.summary()["saturated_fraction"] > 0.5
    assert "saturated" in repr(result)


def test_quantisation_rounds_the_measured_position_to_the_step() -> None:
    step = 1e-4
    result = run({"scheme": ILC, "trials": 3, "axes": {"x": {}}, "rig": {"quantisation": {"step": step}}})
    axis = result.axes["x"]
    measured = axis.r[None] - axis.e  # no noise: e = r - q round(y / q)
    assert np.max(np.abs(measured / step - np.round(measured / step))) < 1e-6
    assert np.max(np.abs(measured - axis.y)) <= step / 2 + 1e-12
    assert np.max(np.abs(measured - axis.y)) > step / 4  # it does round


def test_friction_opposes_the_velocity() -> None:
    fc, fv = 0.3, 2.0
    result = run({"scheme": ILC, "trials": 2, "axes": {"y": {}}, "rig": {"friction": {"coulomb": fc, "viscous": fv}}})
    axis = result.axes["y"]
    assert axis.rig is not None
    force, y = axis.rig["acting"][..., 0], axis.y[..., 0]
    v = np.diff(y, axis=1) / axis.dt
    moving = np.abs(v) > 1e-6
    assert moving.sum() > 100
    assert np.all(np.sign(force[:, 1:][moving]) == -np.sign(v[moving]))
    np.testing.assert_allclose(force[:, 1:][moving], -(fc * np.sign(v) + fv * v)[moving], rtol=1e-9)


def test_delay_hands_the_drive_u_samples_later() -> None:
    result = run({"scheme": ILC, "trials": 2, "axes": {"x": {}}, "rig": {"delay": {"samples": 3}}})
    axis = result.axes["x"]
    assert axis.rig is not None
    np.testing.assert_allclose(axis.rig["applied"][:, 3:], axis.u[:, :-3], atol=1e-12)
    assert np.max(np.abs(axis.rig["applied"][:, :3])) < 1e-12  # the register starts empty in every trial


def test_reset_error_changes_the_initial_state_of_ilc_only() -> None:
    rig = {"reset_error": {"position_std": 1e-4, "velocity_std": 1e-3}}
    ilc = run({"scheme": ILC, "trials": 3, "axes": {"x": {}}})
    ilc_reset = run({"scheme": ILC, "trials": 3, "axes": {"x": {}}, "rig": rig})
    first = ilc_reset.axes["x"].y[:, 0, 0]  # y(0) = C x0: the position the reset left, new every trial
    assert np.all(np.abs(first) > 1e-7) and len(set(first.tolist())) == 3
    assert np.max(np.abs(ilc.axes["x"].y[:, 0, 0])) < 1e-15
    rc = run({"scheme": RC, "trials": 3, "axes": {"x": {}}})
    rc_reset = run({"scheme": RC, "trials": 3, "axes": {"x": {}}, "rig": rig})
    np.testing.assert_allclose(rc_reset.axes["x"].e, rc.axes["x"].e, rtol=0, atol=1e-13)


def test_random_disturbance_is_band_limited_new_every_trial_and_seeded() -> None:
    rig = {"random_disturbance": {"std": 0.1, "bandwidth_hz": 2.0}, "seed": 4}
    spec = {"scheme": ILC, "trials": 20, "axes": {"x": {}}, "rig": rig}
    axis = run(spec).axes["x"]
    assert axis.rig is not None
    d = axis.rig["acting"][..., 0]
    assert np.std(d) == pytest.approx(0.1, rel=0.25)
    assert np.max(np.abs(d[1] - d[0])) > 0.05  # not repeating
    spectrum = np.abs(np.fft.rfft(d, axis=1)) ** 2
    freqs = np.fft.rfftfreq(d.shape[1], axis.dt)
    assert spectrum[:, freqs > 10].sum() < 0.01 * spectrum.sum()  # band-limited
    np.testing.assert_array_equal(run(spec).axes["x"].rig["acting"], axis.rig["acting"])
    other = run({**spec, "rig": {**rig, "seed": 5}}).axes["x"].rig
    assert other is not None and not np.array_equal(other["acting"], axis.rig["acting"])


def test_coloured_noise_enters_the_measurement() -> None:
    rig = {"coloured_noise": {"std": 1e-4, "bandwidth_hz": 0.5}}
    axis = run({"scheme": ILC, "trials": 10, "axes": {"x": {}}, "rig": rig}).axes["x"]
    noise = axis.r[None, :, 0] - axis.y[..., 0] - axis.e[..., 0]  # e = r - y - n
    assert np.std(noise) == pytest.approx(1e-4, rel=0.5)
    assert np.corrcoef(noise.ravel()[:-1], noise.ravel()[1:])[0, 1] > 0.9  # low-pass: neighbours alike


@pytest.mark.parametrize(
    ("rig", "field"),
    [
        ({"saturation": {"limit": -1.0}}, ("rig", "saturation", "limit")),
        ({"friction": {"coulomb": -0.1}}, ("rig", "friction", "coulomb")),
        ({"rate_limit": {"rate": 0.0}}, ("rig", "rate_limit", "rate")),
        ({"delay": {"samples": -1}}, ("rig", "delay", "samples")),
        ({"quantisation": {"step": -1e-6}}, ("rig", "quantisation", "step")),
        ({"resonance": {"damping": 1.5}}, ("rig", "resonance", "damping")),
        ({"stiction": {}}, ("rig", "stiction")),
    ],
)
def test_negative_limits_and_unknown_effects_name_the_field(rig: dict, field: tuple) -> None:
    with pytest.raises(ValidationError) as info:
        check_spec({"scheme": ILC, "rig": rig})
    assert info.value.errors()[0]["loc"] == field


@pytest.mark.parametrize(
    ("spec", "field", "words"),
    [
        ({"rig": {"delay": {"samples": 200}}}, "rig.delay.samples", "not shorter than a trial (N = 200)"),
        ({"rig": {"saturation": {"limit": 3.0}}}, "rig.saturation.limit", "below the 4.49 the reference needs"),
        ({"axes": {"x": {}, "y": {"rig": {"saturation": {"limit": 3.0}}}}}, "axes.y.rig.saturation.limit", "4.49"),
        ({"rig": {"rate_limit": {"rate": 5.0}}}, "rig.rate_limit.rate", "the reference needs"),
        ({"rig": {"resonance": {"frequency_hz": 50.0}}}, "rig.resonance.frequency_hz", "below Nyquist, 50 Hz"),
        ({"rig": {"random_disturbance": {"bandwidth_hz": 60.0}}}, "rig.random_disturbance.bandwidth_hz", "Nyquist"),
    ],
)
def test_what_the_axis_cannot_have_is_refused_naming_the_field(spec: dict, field: str, words: str) -> None:
    with pytest.raises(SpecError) as info:
        check_spec({"scheme": ILC, **spec})
    assert info.value.field == field
    assert words in info.value.message


def test_a_rig_with_no_effect_keeps_the_linear_simulation() -> None:
    spec = {"scheme": ILC, "trials": 5, "axes": {"x": {}}}
    plain, empty = run(spec), run({**spec, "rig": {}})
    assert empty.axes["x"].design["simulation"] == "delay-lines"
    np.testing.assert_array_equal(empty.axes["x"].e, plain.axes["x"].e)


def test_error_spectrum_separates_what_repeats_from_what_does_not() -> None:
    n, dt = 200, 0.01
    t = np.arange(n) * dt
    rng = np.random.default_rng(0)
    e = 1e-3 * np.sin(2 * np.pi * 5 * t)[None, :, None] + 1e-4 * rng.standard_normal((10, n, 1))
    spectrum = error_spectrum(e, dt)
    freqs = np.array(spectrum["frequency_hz"])
    repeating, non_repeating = np.array(spectrum["repeating"][0]), np.array(spectrum["non_repeating"][0])
    assert freqs[np.argmax(repeating)] == 5.0 and repeating.max() == pytest.approx(1e-3, rel=0.05)
    assert np.median(non_repeating) == pytest.approx(1e-4 * 2 / np.sqrt(n) * np.sqrt(0.9), rel=0.3)
    assert spectrum["repeating_share"][0] == pytest.approx(0.5e-6 / (0.5e-6 + 1e-8), rel=0.02)


def test_a_rig_run_shows_a_non_repeating_error_a_nominal_one_does_not() -> None:
    """Nominal, what changes over trials 21-30 is the learning still under way (under 10 %); with the random
    disturbance most of the error no longer repeats."""
    spec = {"scheme": ILC, "trials": 30, "axes": {"x": {}}}
    nominal = error_spectrum(run(spec).axes["x"].e[-10:], 0.01)
    disturbed = error_spectrum(run({**spec, "rig": {"random_disturbance": {}}}).axes["x"].e[-10:], 0.01)
    assert nominal["repeating_share"][0] > 0.9
    assert disturbed["repeating_share"][0] < 0.4


def test_every_effect_has_a_model_and_the_catalog_offers_it() -> None:
    assert set(EFFECTS) == set(RigSpec.model_fields) - {"seed"}
    offered = catalog()["rig"]
    assert list(offered) == list(EFFECTS)
    assert offered["saturation"]["defaults"] == {"limit": 10.0}
