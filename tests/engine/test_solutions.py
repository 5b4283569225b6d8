"""Riccati solutions shared through the store on disk (ILCRC_SOLUTIONS), as the service's workers do."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ilcrc.engine import design_axes, solutions

SPEC = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "samples": 24, "axes": {"x": {}}}


def _design(spec: dict = SPEC):
    ((_, des),) = design_axes(spec)
    return des


@pytest.fixture
def store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv(solutions.ENV, str(tmp_path))
    solutions.forget()
    yield tmp_path
    solutions.forget()


def test_a_new_process_finds_the_solutions_on_disk(store: Path) -> None:
    first = _design()
    files = sorted(store.glob("*.npz"))
    assert len(files) == 2  # the state feedback and the estimator
    written = {path: path.stat().st_mtime_ns for path in files}
    solutions.forget()  # what a fresh worker process starts with
    second = _design()
    assert {path: path.stat().st_mtime_ns for path in store.glob("*.npz")} == written  # nothing re-solved
    for name in ("K", "Lo"):
        np.testing.assert_array_equal(second.lqr[name].k, first.lqr[name].k)
    np.testing.assert_array_equal(second.controller.a, first.controller.a)


def test_a_retune_writes_only_the_new_state_feedback(store: Path) -> None:
    _design()
    solutions.forget()
    _design({**SPEC, "weights": {"q1": 5.0, "q2": 0.01, "r": 1.0}})
    assert len(list(store.glob("*.npz"))) == 3


def test_a_stored_solution_that_fails_the_residual_check_is_solved_again(store: Path) -> None:
    first = _design()
    for path in store.glob("*.npz"):
        with np.load(path) as data:
            np.savez(path, x=data["x"] * 1.01, solver=data["solver"])
    solutions.forget()
    again = _design()
    for name in ("K", "Lo"):
        np.testing.assert_array_equal(again.lqr[name].k, first.lqr[name].k)
        assert again.lqr[name].residual <= 1e-10


def test_an_unreadable_file_is_solved_again(store: Path) -> None:
    first = _design()
    for path in store.glob("*.npz"):
        path.write_bytes(b"not a solution")
    solutions.forget()
    again = _design()
    np.testing.assert_array_equal(again.lqr["K"].k, first.lqr["K"].k)
    for path in store.glob("*.npz"):
        with np.load(path) as data:
            assert set(data.files) == {"x", "solver", "poles"}  # X, who solved it, A - BK's eigenvalues
    assert not list(store.glob("*.tmp"))
