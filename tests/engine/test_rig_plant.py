"""The rig stepped a sample at a time with the controller outside (`rig.plant.RigPlant`, what `ilcrc rig simulate`
serves over UDP) is the in-process rig simulation: a plain loop of the Stepper and RigPlant gives the run's y, u and
e to 1e-9 of their size, with every effect on (random ones included, from the same seeds), ILC and RC."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import SpecError, design_axes, parse_spec, prepare, run
from ilcrc.engine.rig.plant import RigPlant
from ilcrc.engine.stepper import Stepper

from .cases import SCHEMES, coupled_mimo, plant_spec, scheme_id
from .test_rig import BITING

EVERY = {**BITING, "random_disturbance": {}, "reset_error": {}, "coloured_noise": {}, "seed": 4}
"""The deterministic effects biting (test_rig.py's) and the random ones at their defaults."""


def _stepped(spec: dict) -> dict[str, dict[str, np.ndarray]]:
    """y (true), u, e per axis (trials, N, channels) of the Stepper against RigPlant, sample by sample."""
    parsed = parse_spec(spec)
    ilc = parsed.scheme.mode == "ilc"
    out = {}
    for problem, des in design_axes(spec):
        plant, stepper = RigPlant(problem, parsed.trials, ilc=ilc), Stepper(des)
        n = problem.n_samples
        y, u, e = (np.empty((parsed.trials, n, k)) for k in (plant.m, plant.p, plant.m))
        for k in range(parsed.trials):
            plant.start_trial(k)
            if k:
                stepper.end_trial()
            for i in range(n):
                e[k, i] = problem.reference[i] - plant.measure()
                y[k, i] = plant.y
                u[k, i] = stepper.step(e[k, i])
                plant.apply(u[k, i])
        out[problem.name] = {"y": y, "u": u, "e": e}
    return out


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_the_plant_stepped_against_the_stepper_is_the_rig_simulation(scheme: dict) -> None:
    spec = {
        "scheme": scheme,
        "trials": 3,
        "axes": {"y": {}, "z": {}},
        "rig": EVERY,
        "noise": {"std": 1e-5, "seed": 2},
        "disturbance": {"amplitude": 2.0, "harmonic": 5},
        "true_plant": {"gain": 1.2, "pole_scale": 0.0},
    }
    result = run(spec)
    for name, signals in _stepped(spec).items():
        for key, mine in signals.items():
            theirs = getattr(result.axes[name], key)
            assert np.max(np.abs(mine - theirs)) <= 1e-9 * np.max(np.abs(theirs)), (name, key)


def test_without_rig_effects_it_is_the_linear_loop_and_a_plant_with_d_is_refused() -> None:
    scheme = {"mode": "rc", "models": 2, "error_path": "current"}
    spec = {"scheme": scheme, "trials": 2, "axes": {"x": {}}, "noise": {"std": 1e-4, "seed": 1}}
    signals, result = _stepped(spec)["x"], run(spec)
    assert np.max(np.abs(signals["e"] - result.axes["x"].e)) <= 1e-9 * np.max(np.abs(result.axes["x"].e))
    t = np.arange(16) / 16
    reference = np.column_stack([np.sin(np.pi * t) ** 2, 0.5 * np.sin(2 * np.pi * t)]).tolist()
    spec = {"scheme": scheme, "plant": plant_spec(coupled_mimo(feedthrough=True)), "reference": reference}
    (problem,) = prepare(spec).axes
    with pytest.raises(SpecError, match="strictly proper") as info:
        RigPlant(problem, 1, ilc=False)
    assert info.value.field == "axes.x.plant"
