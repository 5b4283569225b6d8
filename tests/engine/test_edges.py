"""No raw exception from any public entry point (issue 27): a hypothesis search of the edges of the input space
through `run`, `analyse`, `preview` and `Stepper` (and `dlqr` on its own), every scheme and every family.

The plants: unstable and non-minimum-phase ones, poles and zeros on the unit circle (z = 1, -1, e^(+-j theta)),
relative degree 0 to 3, and coupled 2 x 2 state-space plants; weights (q1, q2, r, qo1, qo2, ro and the families'
parameters) log-uniform from 1e-12 to 1e12; N from the minimum, 10, to 48 for the paper's designs (15 for a 2 x 2
plant) and to 200 for the lifted families. Each example either returns finite results that agree with an
independent computation, or raises an EngineError whose `field` is a field of the spec and whose message says
why. Bounded for the quick tier: EXAMPLES examples per test, each within DEADLINE; the test at N = 2000 is fixed.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, note, settings
from hypothesis import strategies as st
from scipy import linalg, signal

from ilcrc.engine import EngineError, RunSpec, analyse, design_axes, run
from ilcrc.engine.baselines.learning import PlugInRc
from ilcrc.engine.baselines.plug_in_rc import plug_in_controller
from ilcrc.engine.plants import Plant
from ilcrc.engine.preview import preview
from ilcrc.engine.riccati import RESIDUAL_TOL, RiccatiError, dlqr
from ilcrc.engine.stepper import Stepper

from . import reference_sim
from .edge_cases import baseline_specs, paper_specs, weight

LONGER = os.environ.get("ILCRC_EDGE_EXAMPLES")
"""A longer, random search (`ILCRC_EDGE_EXAMPLES=2000 pytest tests/engine/test_edges.py`); unset, the suite's."""
EXAMPLES = int(LONGER or 40)
"""Examples per search: the suite's 40 are the same every run (derandomized, no example database)."""
DEADLINE = 20_000
"""Milliseconds one example may take (most take 0.05-0.5 s; a design whose every Riccati method fails ~3 s)."""
SEARCH = settings(
    max_examples=EXAMPLES,
    deadline=DEADLINE,
    database=None,
    derandomize=LONGER is None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
AGREE = 1e-5
"""Relative agreement asked of the independent checks. The engine's own tests ask 1e-9 on the gantry; here weights
of 1e12, plants that grow 1e8-fold in a trial and repeated poles on the circle spend more digits (RC-2 on
1/(z - 1)^3: the delay-line simulation and the Stepper differ by 1.0e-6 of max |u| after three periods)."""


def _refused(exc: EngineError) -> None:
    """An engine error names a field of the spec and says why."""
    assert exc.message, exc
    assert exc.field.split(".")[0] in RunSpec.model_fields, exc


def _attempt(entry: Callable[[dict], Any], spec: dict) -> Any:
    """The entry point's answer, or None when it raised an EngineError (checked for its field and reason)."""
    try:
        answer = entry(spec)
    except EngineError as exc:
        _refused(exc)
        event(f"{entry.__name__}: {type(exc).__name__} under {exc.field.split('.')[0]}")
        return None
    event(f"{entry.__name__}: answered")
    return answer


def _agrees(got: np.ndarray, want: np.ndarray, what: str, scale: float | None = None) -> None:
    """got = want to AGREE relative to `scale` (the largest |want| unless given), or to 1e-15 where the signal is
    itself rounding."""
    scale = np.max(np.abs(want)) if scale is None else scale
    assert np.all(np.isfinite(got)), what
    assert np.max(np.abs(got - want)) <= AGREE * max(scale, 1e-9), what


@SEARCH
@given(spec=paper_specs())
def test_the_paper_variants_answer_at_the_edges_or_say_why(spec: dict) -> None:
    """run: finite signals that a plainly time-stepped loop (reference_sim) reproduces, designs whose residuals
    and spectra check out; analyse and preview agree with it; the Stepper reproduces its u."""
    note(repr(spec))
    result = _attempt(run, spec)
    report, ahead = _attempt(analyse, spec), _attempt(preview, spec)
    if result is None:
        return
    ((problem, des),) = design_axes(spec)
    axis = result.axes["x"]
    assert all(np.all(np.isfinite(s)) for s in (axis.y, axis.u, axis.e))
    assert all(res <= RESIDUAL_TOL for res in axis.design["residuals"].values())
    assert np.max(np.abs(des.feedback_eigs)) < 1.0 + 1e-9  # Section 4.2's estimator part is eig(A): the plant
    if report is not None:
        assert report["axes"]["x"]["spectral_radius"] == axis.design["slowest_mode"]
    if ahead is not None and ahead["mse"] is not None:
        np.testing.assert_array_equal(ahead["mse"], result.mse)
    if des.internal_model.harmonics is None:  # the independent delay-line simulation has the N-tap model only
        steps = reference_sim.simulate(
            des, problem.true_plant, problem.reference, problem.disturbance, np.zeros_like(axis.e), spec["trials"]
        )
        for name in ("y", "u", "e"):
            _agrees(getattr(axis, name), steps[name], name)
    stepper = Stepper(des)  # a band-limited model too: the Stepper steps it densely (issue 29)
    for k in range(axis.e.shape[0]):
        u = np.array([stepper.step(e) for e in axis.e[k]])
        stepper.end_trial()
        _agrees(u, axis.u[k], f"Stepper u, trial {k + 1}", scale=np.max(np.abs(axis.u)))


@SEARCH
@given(spec=baseline_specs())
def test_the_classical_families_answer_at_the_edges_or_say_why(spec: dict) -> None:
    """run: finite signals; a lifted family's relative degree is deg den - deg num and its trials are y = G u with
    G from scipy's impulse response; the plug-in RC's periods are its loop's time response. analyse agrees."""
    note(repr(spec))
    result = _attempt(run, spec)
    report = _attempt(analyse, spec)
    if result is None:
        return
    axis = result.axes["x"]
    assert all(np.all(np.isfinite(s)) for s in (axis.y, axis.u, axis.e))
    cond = axis.design["condition"]
    if report is not None:
        assert report["axes"]["x"]["condition"] == cond
    num, den = np.trim_zeros(np.asarray(spec["plant"]["num"]), "f"), spec["plant"]["den"]
    n = axis.e.shape[1]
    if spec["scheme"]["family"] != "plug-in-rc":
        assert cond["relative_degree"] == len(den) - len(num)
        impulse = np.r_[1.0, np.zeros(n - 1)]  # num(z)/den(z) in powers of 1/z, by scipy's direct-form filter
        h = signal.lfilter(np.r_[np.zeros(len(den) - len(num)), num], den, impulse)
        g = linalg.toeplitz(h, np.zeros(n))
        _agrees(axis.y[:, :, 0], axis.u[:, :, 0] @ g.T, "y = G u")
    else:
        plant = Plant.from_tf(list(num), den, 0.01)
        controller, _ = plug_in_controller(plant, n, PlugInRc(**spec["learning"]))
        parts = (control.ss(x.a, x.b, x.c, x.d, 0.01) for x in (plant, controller))
        loop = control.feedback(next(parts) * next(parts), 1)
        r = np.tile(np.asarray(spec["reference"]), spec["trials"])
        response = control.forced_response(loop, T=np.arange(r.size) * 0.01, U=r)
        _agrees(axis.y[:, :, 0].reshape(-1), np.asarray(response.outputs), "y of the plug-in RC's loop")


UNSTABLE = {"num": [1.0], "den": [1.0, -1.2], "dt": 0.01}


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"scheme": {"family": "norm-optimal"}, "plant": UNSTABLE}, "plant"),
        ({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "plant": UNSTABLE}, None),
    ],
)
def test_at_n_2000_a_run_answers_or_says_why(spec: dict, field: str | None) -> None:
    """The longest trial: a lifted family on an unstable plant refused at once (its growth is 1e158), a paper
    variant on the same plant designed (by the spectral route) and run."""
    spec = {**spec, "samples": 2000, "trials": 2}
    if field is None:
        result = run(spec)
        assert result.axes["x"].e.shape[1] == 2000 and np.all(np.isfinite(result.mse))
        return
    with pytest.raises(EngineError) as info:
        run(spec)
    assert info.value.field == field


@st.composite
def riccati_problems(draw: st.DrawFn) -> tuple[np.ndarray, ...]:
    """(A, B, Q, R) with n 1-5, p 1-2: any A (unstable, on the circle), Q and R diagonal with entries from 1e-12
    to 1e12 and exact zeros (singular), or rank-one."""
    n, p = draw(st.integers(1, 5)), draw(st.integers(1, 2))
    entries = st.floats(-1.5, 1.5)
    a = np.array([[draw(entries) for _ in range(n)] for _ in range(n)])
    b = np.array([[draw(entries) for _ in range(p)] for _ in range(n)])
    diagonal = st.one_of(st.just(0.0), weight)

    def psd(size: int) -> np.ndarray:
        if draw(st.booleans()):
            return np.diag([draw(diagonal) for _ in range(size)])
        v = np.array([draw(entries) for _ in range(size)])
        return np.outer(v, v)

    return a, b, psd(n), psd(p)


@settings(SEARCH, max_examples=4 * EXAMPLES)
@given(problem=riccati_problems())
def test_dlqr_answers_every_dare_or_says_why(problem: tuple[np.ndarray, ...]) -> None:
    """A stabilising solution whose residual and closed loop check out, or a RiccatiError (an EngineError)."""
    a, b, q, r = problem
    note(repr(problem))
    try:
        sol = dlqr(a, b, q, r)
    except RiccatiError as exc:
        assert exc.message and exc.field in ("", "a", "b", "q", "r")
        return
    assert np.all(np.isfinite(sol.k)) and np.all(np.isfinite(sol.x))
    assert sol.residual <= RESIDUAL_TOL
    assert np.max(np.abs(np.linalg.eigvals(a - b @ sol.k))) < 1.0
