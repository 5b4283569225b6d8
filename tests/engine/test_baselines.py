"""The classical baselines (docs/design.md, section 7), each against an independent check: norm-optimal against
its lifted closed form solved as a least-squares problem, P-type against the error recursion (8), gradient
against its monotone decrease, plug-in RC against python-control's time-domain simulation."""

from __future__ import annotations

import control
import numpy as np
import pytest
from pydantic import ValidationError
from scipy import signal

from ilcrc.engine import run
from ilcrc.engine.baselines import registered
from ilcrc.engine.baselines.learning import PlugInRc
from ilcrc.engine.baselines.plug_in_rc import memory, plug_in_controller
from ilcrc.engine.baselines.qfilter import fir
from ilcrc.engine.errors import DesignError
from ilcrc.engine.lifted import relative_degree
from ilcrc.engine.plants import Plant, gantry_axis
from ilcrc.engine.references import pick_and_place

FAMILIES = [family.name for family in registered()]

N = 200


def _markov_g(n: int) -> np.ndarray:
    """G of (5) from scipy's impulse response of the gantry axis (no engine code): G[i, j] = h(i - j)."""
    plant = gantry_axis()
    _, (h,) = signal.dimpulse((plant.a, plant.b, plant.c, plant.d, plant.dt), n=n)
    return np.array([[h[i - j, 0] if i >= j else 0.0 for j in range(n)] for i in range(n)])


def _axis_y(family: str, learning: dict | None = None, trials: int = 30) -> np.ndarray:
    spec = {"scheme": {"family": family}, "axes": {"y": {}}, "trials": trials}
    result = run(spec if learning is None else {**spec, "learning": learning})
    return result.axes["y"]


def test_norm_optimal_is_the_minimiser_of_its_cost_every_trial() -> None:
    q, r = 1.0, 1e-6
    axis = _axis_y("norm-optimal", {"q": q, "r": r})
    g = _markov_g(N)
    stacked = np.vstack([np.sqrt(q) * g, np.sqrt(r) * np.eye(N)])
    for k in range(axis.e.shape[0] - 1):
        e_k = axis.e[k, :, 0]
        step, *_ = np.linalg.lstsq(stacked, np.r_[np.sqrt(q) * e_k, np.zeros(N)], rcond=None)
        np.testing.assert_allclose(
            axis.u[k + 1, :, 0], axis.u[k, :, 0] + step, rtol=1e-6, atol=1e-9 * np.abs(step).max()
        )


def test_p_type_follows_the_error_recursion_8() -> None:
    """e_{k+1} = (I - G L) e_k with L = gamma S (u_{k+1}(i) = u_k(i) + gamma e_k(i + 1), relative degree 1)."""
    gamma = 30.0
    axis = _axis_y("p-type", {"gamma": gamma}, trials=20)
    g = _markov_g(N)
    lmat = gamma * np.eye(N, k=1)
    t = np.eye(N) - g @ lmat
    for k in range(axis.e.shape[0] - 1):
        np.testing.assert_allclose(axis.e[k + 1, :, 0], t @ axis.e[k, :, 0], rtol=1e-7, atol=1e-12)


def test_gradient_decreases_the_error_norm_every_trial() -> None:
    """beta < 2 / ||G||^2 makes ||I - G beta G^T||_2 < 1: the error's 2-norm falls every trial."""
    result = run({"scheme": {"family": "gradient"}, "trials": 100})
    for axis in result.axes.values():
        assert axis.design["condition"]["norm"] < 1.0 and axis.design["condition"]["monotonic"]
        norms = np.linalg.norm(axis.e[:, :, 0], axis=1)
        assert np.all(np.diff(norms) < 0)
    beta = 2.2 / np.linalg.norm(_markov_g(N), 2) ** 2
    too_large = _axis_y("gradient", {"beta": beta}, trials=5)
    assert not too_large.design["condition"]["monotonic"]


def test_p_type_reports_why_it_rises_before_it_falls() -> None:
    """rho(I - GL) < 1 (it converges in theory) with ||I - GL|| far above 1: the MSE rises by orders first."""
    axis = _axis_y("p-type", {"gamma": 1000.0}, trials=20)
    cond = axis.design["condition"]
    assert cond["spectral_radius"] < 1.0 < 10.0 < cond["norm"]
    assert cond["converges"] and not cond["monotonic"]
    assert axis.mse[-1] > 1e6 * axis.mse[0]


def test_the_rc_memory_is_z_to_the_minus_n_q_over_one_minus_z_to_the_minus_n_q() -> None:
    """e to w: gamma z^(lead - N) Q(z) / (1 - z^-N Q(z)), Q(z) = sum_j q_j z^j."""
    taps, gamma, lead, n = fir(20.0, 0.01), 0.5, 3, 40
    a, b, c = memory(taps, gamma, lead, n)
    half = taps.size // 2
    for z in (1.1 * np.exp(0.3j), 0.7 + 0.9j, -1.3):
        q = sum(t * z**j for t, j in zip(taps, range(-half, half + 1), strict=True))
        expected = gamma * z ** (lead - n) * q / (1 - z ** (-n) * q)
        got = (c @ np.linalg.solve(z * np.eye(a.shape[0]) - a, b))[0, 0]
        assert got == pytest.approx(expected, rel=1e-9)


def test_plug_in_rc_is_python_controls_time_domain_simulation() -> None:
    periods = 6
    result = run({"scheme": {"family": "plug-in-rc"}, "axes": {"y": {}}, "trials": periods})
    plant = gantry_axis()
    controller, _ = plug_in_controller(plant, N, PlugInRc())
    p_ss = control.ss(plant.a, plant.b, plant.c, plant.d, plant.dt)
    c_ss = control.ss(controller.a, controller.b, controller.c, controller.d, plant.dt)
    loop = control.feedback(p_ss * c_ss, 1)
    r = np.tile(pick_and_place("y", N), periods)
    response = control.forced_response(loop, T=np.arange(r.size) * plant.dt, U=r)
    y = result.axes["y"].y[:, :, 0].reshape(-1)
    np.testing.assert_allclose(y, response.outputs, rtol=0, atol=1e-9 * np.abs(r).max())


def test_every_family_learns_on_the_gantry_with_its_defaults_and_reports_its_condition() -> None:
    for family in FAMILIES:
        result = run({"scheme": {"family": family}, "trials": 200})
        assert result.mse[-1] < 1e-3 * result.mse[0], family
        cond = result.axes["x"].design["condition"]
        assert {"spectral_radius", "norm", "converges", "monotonic"} <= set(cond), family
        assert result.spec["learning"], family  # the defaults are stored with the run


def test_the_paper_family_is_the_default_and_keeps_its_numbers() -> None:
    scheme = {"mode": "rc", "models": 1, "error_path": "current"}
    plain = run({"scheme": scheme, "trials": 5})
    named = run({"scheme": {"family": "internal-model", **scheme}, "trials": 5})
    np.testing.assert_array_equal(plain.mse, named.mse)
    assert named.spec["scheme"] == scheme


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"scheme": {"family": "p-type"}, "weights": {"q1": 1.0, "q2": 1.0, "r": 1.0}}, ()),
        ({"scheme": {"family": "gradient"}, "learning": {"gamma": 1.0}}, ("learning", "gamma")),
        ({"scheme": {"family": "p-type"}, "learning": {"gamma": 0.0}}, ("learning", "gamma")),
        ({"scheme": {"family": "pid"}}, ("scheme",)),
        ({"scheme": {"family": "plug-in-rc", "mode": "ilc"}}, ("scheme",)),
        ({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "learning": {}}, ("learning",)),
    ],
)
def test_a_bad_baseline_spec_is_refused_naming_its_field(spec: dict, field: tuple) -> None:
    with pytest.raises(ValidationError) as info:
        run(spec)
    assert info.value.errors()[0]["loc"] == field


def test_a_cut_off_above_nyquist_is_refused_under_its_field() -> None:
    with pytest.raises(DesignError) as info:
        run({"scheme": {"family": "phase-lead"}, "learning": {"q_cutoff_hz": 60.0}})
    assert info.value.field == "learning.q_cutoff_hz"


@pytest.mark.parametrize(
    ("num", "den", "n"),
    [
        ([1.0], [1.0, -1.2], 200),  # was 48: its parameters grow by 1.2^199 along the trial
        ([1.0], [1.0, -1.1], 300),  # was 10: the reproduction of issue 27
        ([1.0, -2.0], [1.0, -1.2], 200),  # non-minimum phase, biproper: d = 0
        ([1.0], np.poly([1.2, 0.5]).tolist(), 200),  # d = 2
        ([2.0], np.poly([1.3, 1.1, -0.4]).tolist(), 200),  # d = 3
        ([0.3, 0.1], np.poly([0.9, 0.5]).tolist(), 200),  # stable, d = 1
    ],
)
def test_relative_degree_is_the_first_nonzero_markov_parameter_however_they_grow(
    num: list[float], den: list[float], n: int
) -> None:
    """d of a transfer function is deg den - deg num, whatever the growth of its Markov parameters in a trial."""
    plant = Plant.from_tf(num, den, 0.01)
    assert relative_degree(plant, n) == len(den) - len(num)


def test_a_lifted_family_on_a_plant_growing_beyond_double_precision_in_a_trial_is_refused() -> None:
    """1/(z - 1.1) grows by 2e12 within N = 300 samples: the lifted trials would be rounding (p-type with gamma = 1
    ran to an MSE of 1e77 with d = 10), so every lifted family is refused under `plant`, saying why."""
    reference = np.r_[0, 0, np.sin(np.linspace(0, np.pi, 296)) ** 2, 0, 0].tolist()
    plant = {"num": [1.0], "den": [1.0, -1.1], "dt": 0.01}
    for family in (f.name for f in registered() if f.mode == "ilc"):  # the plug-in RC's loop stabilises the plant
        with pytest.raises(DesignError) as info:
            run({"scheme": {"family": family}, "plant": plant, "reference": reference, "trials": 20})
        assert info.value.field == "plant" and "grows by 2.4e+12" in info.value.message, family


def test_norm_optimal_on_an_unstable_plant_is_its_cost_s_minimiser() -> None:
    """On 1/(z - 1.09) at N = 200 (growth 3e7), q G^T G + r I is not numerically positive definite (its Cholesky
    solve raised numpy's LinAlgError); the step is still the least-squares minimiser and the error falls to
    rounding, with rho(I - GL) = ||I - GL|| < 1 as the symmetric map has."""
    n, q, r = 200, 1.0, 1e-6
    reference = np.r_[0, np.sin(np.linspace(0, np.pi, n - 3)) ** 2, 0, 0]
    spec = {"scheme": {"family": "norm-optimal"}, "learning": {"q": q, "r": r}, "trials": 6}
    axis = run({**spec, "plant": {"num": [1.0], "den": [1.0, -1.09], "dt": 0.01}, "reference": reference.tolist()})
    axis = axis.axes["x"]
    cond = axis.design["condition"]
    assert cond["converges"] and cond["monotonic"] and cond["spectral_radius"] == pytest.approx(cond["norm"], rel=1e-4)
    h = np.r_[0.0, 1.09 ** np.arange(n - 1)]  # the impulse response, h(i) = 1.09^(i - 1)
    g_r = np.array([[h[i - j] if i >= j else 0.0 for j in range(n)] for i in range(n)])[1:, :-1]
    stacked = np.vstack([np.sqrt(q) * g_r, np.sqrt(r) * np.eye(n - 1)])
    errors = np.vstack([np.sqrt(q) * axis.e[:-1, 1:, 0].T, np.zeros((n - 1, axis.e.shape[0] - 1))])
    steps, *_ = np.linalg.lstsq(stacked, errors, rcond=None)  # one column per trial
    for got, step in zip(np.diff(axis.u[:, :-1, 0], axis=0), steps.T, strict=True):
        np.testing.assert_allclose(got, step, rtol=0, atol=1e-6 * np.abs(step).max())
    assert axis.mse[-1] < 1e-15 * axis.mse[0]
