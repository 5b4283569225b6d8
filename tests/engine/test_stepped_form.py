"""The stepped form (what an export carries) is the designed controller: assembled densely, by this test's own
reading of its documented step, it is Design.controller, for the seven schemes, a coupled MIMO plant with D != 0
and a band-limited internal model."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import design_axes
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, coupled_mimo, plant_spec, scheme_id


def _dense(form) -> tuple[np.ndarray, ...]:
    """(Ac, Bc, Cc, Dc, reset) of the form's step, in the state order [vec w_1; ...; vec w_K; x]."""
    n, m = form.n_samples, form.outputs
    sizes = [ring.channels * n for ring in form.rings]
    order = sum(sizes) + form.states
    starts = np.cumsum([0, *sizes])
    # z = [eta_1..eta_K; x; e; o_1..o_K] = zc c + ze e
    z_rows = []
    for k, ring in enumerate(form.rings):
        block = np.zeros((ring.read.shape[0], order))
        block[:, starts[k] : starts[k + 1]] = ring.read
        z_rows.append((block, np.zeros((ring.read.shape[0], m))))
    z_rows.append((np.eye(form.states, order, k=sum(sizes)), np.zeros((form.states, m))))
    z_rows.append((np.zeros((m, order)), np.eye(m)))
    for k, ring in enumerate(form.rings):
        heads = np.zeros((ring.channels, order))
        heads[np.arange(ring.channels), starts[k] + np.arange(ring.channels) * n] = 1.0
        z_rows.append((heads, np.zeros((ring.channels, m))))
    zc, ze = np.vstack([r[0] for r in z_rows]), np.vstack([r[1] for r in z_rows])
    out_c, out_e = form.mix @ zc, form.mix @ ze
    p = form.inputs
    tails, injects, at = [], [], p
    for ring in form.rings:
        tails.append((at, at + ring.channels))
        at += ring.channels
    for ring in form.rings:
        injects.append((at, at + ring.inject.shape[1]))
        at += ring.inject.shape[1]
    shift = np.eye(n, k=1)
    shift[n - 1, 0] = 1.0
    ac, bc = np.zeros((order, order)), np.zeros((order, m))
    for k, ring in enumerate(form.rings):
        rows = slice(starts[k], starts[k + 1])
        ac[rows, rows] = np.kron(np.eye(ring.channels), shift)
        tail_into = np.kron(np.eye(ring.channels), np.eye(n)[:, [n - 1]])
        t0, t1 = tails[k]
        g0, g1 = injects[k]
        ac[rows] += tail_into @ out_c[t0:t1] + ring.inject @ out_c[g0:g1]
        bc[rows] += tail_into @ out_e[t0:t1] + ring.inject @ out_e[g0:g1]
    ac[sum(sizes) :] = out_c[at:]
    bc[sum(sizes) :] = out_e[at:]
    reset = np.r_[np.zeros(sum(sizes), bool), form.reset]
    return ac, bc, out_c[:p], out_e[:p], reset


def _check(spec: dict) -> None:
    for _, des in design_axes(spec):
        form = Stepper(des).form()
        ctrl = des.controller
        for mine, theirs in zip(_dense(form), (ctrl.a, ctrl.b, ctrl.c, ctrl.d), strict=False):
            assert mine.shape == theirs.shape
            assert np.max(np.abs(mine - theirs)) <= 1e-12 * max(1.0, np.max(np.abs(theirs)))
        ilc = des.scheme.mode == "ilc"
        np.testing.assert_array_equal(_dense(form)[4], ctrl.reset)
        assert form.resets_between_trials == ilc


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_the_form_is_the_designed_controller(scheme: dict) -> None:
    _check({"scheme": scheme, "samples": 24, "axes": {"y": {}}})


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_the_form_of_a_coupled_mimo_plant_is_the_designed_controller(scheme: dict) -> None:
    """2x2 with D != 0: two channels per ring, the innovation's (I - D D_l)^-1 of Section 4.2."""
    t = np.arange(16) / 16
    reference = np.column_stack([np.sin(np.pi * t) ** 2, 0.5 * np.sin(2 * np.pi * t)]).tolist()
    _check({"scheme": scheme, "plant": plant_spec(coupled_mimo(feedthrough=True)), "reference": reference})


@pytest.mark.parametrize("scheme", SCHEMES[:2] + SCHEMES[-2:], ids=scheme_id)
def test_a_band_limited_form_has_no_ring_and_is_the_designed_controller(scheme: dict) -> None:
    spec = {"scheme": scheme, "samples": 40, "internal_model": {"harmonics": 4}, "axes": {"x": {}}}
    _check(spec)
    ((_, des),) = design_axes(spec)
    assert Stepper(des).form().rings == ()
