"""The per-sample controller reproduces the simulation's u when fed the simulation's e."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import design_axes, run
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, scheme_id


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_step_reproduces_the_simulated_input(scheme: dict) -> None:
    spec = {"scheme": scheme, "trials": 5, "axes": {"y": {}}, "noise": {"std": 1e-4, "seed": 2}}
    axis = run(spec).axes["y"]
    ((_, des),) = design_axes(spec)
    stepper = Stepper(des)
    u = np.empty_like(axis.u)
    for k in range(axis.e.shape[0]):
        for i in range(axis.e.shape[1]):
            u[k, i] = stepper.step(axis.e[k, i])
        stepper.end_trial()
    assert np.max(np.abs(u - axis.u)) <= 1e-9 * np.max(np.abs(axis.u))
