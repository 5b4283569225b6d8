"""A design run again in the same process (a sweep over noise seeds, a re-run) is the last call's design, with
its trial maps; its numbers are those of a design made afresh, to the bit."""

from __future__ import annotations

import importlib
from collections.abc import Iterator

import numpy as np
import pytest

from ilcrc.engine import design_axes, run, solutions
from ilcrc.engine.riccati import scipy_dlqr

engine_run = importlib.import_module("ilcrc.engine.run")  # the module (`ilcrc.engine.run` is also its function)

SPEC = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "trials": 5,
    "axes": {"x": {}},
    "noise": {"std": 1e-6, "seed": 1},
}
OTHER_SEED = {**SPEC, "noise": {"std": 1e-6, "seed": 2}}


@pytest.fixture(autouse=True)
def _cold() -> Iterator[None]:
    solutions.forget()
    yield
    solutions.forget()


def _design(spec: dict, **kwargs: object):
    ((_, des),) = design_axes(spec, **kwargs)
    return des


def test_another_seed_reuses_the_design_and_gives_the_numbers_of_a_fresh_one() -> None:
    first = _design(SPEC)
    run(SPEC)
    again = run(OTHER_SEED)
    assert _design(OTHER_SEED) is first and first.trial_maps  # designed once, its trial map made once
    solutions.forget()  # what the benchmark does before timing a cold design: nothing is reused
    assert _design(OTHER_SEED) is not first
    fresh = run(OTHER_SEED)
    for signal in ("y", "u", "e"):
        np.testing.assert_array_equal(getattr(again.axes["x"], signal), getattr(fresh.axes["x"], signal))
    assert again.axes["x"].design == fresh.axes["x"].design


def test_only_the_last_calls_designs_are_kept() -> None:
    first = _design(SPEC)
    retuned = _design({**SPEC, "weights": {"q1": 5.0, "q2": 0.01, "r": 1.0}})
    assert retuned is not first
    assert _design(SPEC) is not first  # dropped when the retune was designed


def test_another_solver_designs_afresh_every_time() -> None:
    baseline = _design(SPEC, solver=scipy_dlqr)
    assert _design(SPEC, solver=scipy_dlqr) is not baseline
    assert _design(SPEC) is not baseline


def test_a_design_of_more_than_kept_samples_is_not_kept(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(engine_run, "KEPT_SAMPLES", 100)  # SPEC's N is the gantry's 200
    first = _design(SPEC)
    assert _design(SPEC) is not first
