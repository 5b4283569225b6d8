"""The registry of controller structures: a structure registered at run time is offered by the catalog,
accepted by Scheme, designed, simulated, stepped and analysed, and refused again once unregistered."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from pydantic import ValidationError

from ilcrc.engine import catalog, design_axes, parse_spec, run
from ilcrc.engine.analysis import equivalent_h
from ilcrc.engine.controller import Controller, Design
from ilcrc.engine.design import weight_sizes
from ilcrc.engine.internal_model import InternalModel
from ilcrc.engine.loops import Loop
from ilcrc.engine.plants import Plant
from ilcrc.engine.spec import Scheme
from ilcrc.engine.stepper import Stepper
from ilcrc.engine.structures import BUILT_IN, Lqr, Structure, Weighting, register, registered, unregister

from .cases import SCHEMES
from .reference_sim import SIMULATED

TOY = {"mode": "ilc", "models": 9, "error_path": "current"}


class Idle(Structure):
    """A toy structure that never acts (u = 0): one controller state, no Riccati equation."""

    mode, models, section = "ilc", 9, "none"
    title = "a controller that never acts"
    error_paths = ("current",)
    observer_weights = ()

    def design_around(self, scheme: Scheme, plant: Plant, im: InternalModel, weighting: Weighting, lqr: Lqr) -> Design:
        controller = Controller(
            a=np.zeros((1, 1)),
            b=np.zeros((1, plant.m)),
            c=np.zeros((plant.p, 1)),
            d=np.zeros((plant.p, plant.m)),
            reset=np.ones(1, bool),
            delay_lines=(),
        )
        return Design(
            scheme=scheme,
            plant=plant,
            n_samples=im.n_samples,
            controller=controller,
            internal_model=im,
            gains={},
            feedback=np.zeros((0, 0)),
            estimator=plant.a,
            lqr={},
        )

    def equivalent_h(self, des: Design, zs: np.ndarray) -> np.ndarray:
        return np.zeros((len(zs), des.plant.p, des.plant.p))

    def loop(self, des: Design) -> Loop:
        return IdleLoop(des)


class IdleLoop(Loop):
    rings = ()

    def step(self, e: np.ndarray) -> np.ndarray:
        return np.zeros(self.b.shape[1])

    def mixing_form(self) -> tuple[tuple, np.ndarray]:
        n, m, p = self.x.size, self.c.shape[0], self.b.shape[1]
        return (), np.zeros((p + n, n + m))


@pytest.fixture
def toy() -> Iterator[None]:
    register(Idle())
    yield
    unregister("ilc", 9)


def test_a_registered_structure_is_offered_designed_simulated_and_stepped(toy: None) -> None:
    offered = catalog()
    assert 9 in offered["choices"]["models"]
    assert {"mode": "ilc", "models": 9, "error_path": "previous"} in offered["impossible"]
    assert {"mode": "rc", "models": 9, "error_path": "current"} in offered["impossible"]
    spec = {"scheme": TOY, "weights": {"q1": 1.0, "q2": 1.0, "r": 1.0}, "samples": 20, "trials": 3, "axes": {"x": {}}}
    ((problem, des),) = design_axes(spec)
    assert isinstance(des.controller, Controller) and des.lqr == {}
    assert set(weight_sizes(des.scheme, des.plant, des.n_samples)) == {"weights.q1", "weights.q2", "weights.r"}
    result = run(spec)
    np.testing.assert_array_equal(result.axes["x"].u, 0.0)  # it never acts: every trial is the reference
    np.testing.assert_allclose(result.mse, np.mean(problem.reference**2))
    assert np.all(Stepper(des).step(np.ones(1)) == 0.0)
    assert equivalent_h(des, np.exp(1j * np.linspace(0.1, 3.0, 4))).shape == (4, 1, 1)
    with pytest.raises(ValidationError, match="error_path must be 'current'"):
        parse_spec({**spec, "scheme": {**TOY, "error_path": "previous"}})


def test_an_unregistered_structure_is_refused() -> None:
    assert 9 not in catalog()["choices"]["models"]
    with pytest.raises(ValidationError, match="Input should be 1 or 2"):
        Scheme(**TOY)


def test_a_key_is_registered_once() -> None:
    with pytest.raises(ValueError, match="already registered"):
        register(registered()[0])


def test_the_test_schemes_are_those_of_the_registry() -> None:
    assert [(s["mode"], s["models"], s["error_path"]) for s in SCHEMES] == [
        (s.mode, s.models, path) for s in registered() for path in s.error_paths
    ]
    assert len(SCHEMES) == 7


def test_every_built_in_structure_has_an_independent_reference_simulation() -> None:
    assert {s.key for s in BUILT_IN} == set(SIMULATED)
