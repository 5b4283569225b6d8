"""A classical family is one record: a toy one registered in one line is accepted by the spec, listed by the
catalog, designed and simulated like a built-in one (the same numbers as the p-type law it copies), and
refused again once unregistered."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from pydantic import ValidationError

from ilcrc.engine import analyse, catalog, run
from ilcrc.engine.baselines import register, unregister
from tests.support.toy_family import TOY

SPEC = {"scheme": {"family": TOY.name}, "trials": 6, "samples": 60, "learning": {"gamma": 25.0}}


@pytest.fixture
def toy() -> Iterator[None]:
    register(TOY)
    yield
    unregister(TOY.name)


def test_a_registered_family_runs_as_the_law_it_defines(toy: None) -> None:
    result = run(SPEC)
    same = run({**SPEC, "scheme": {"family": "p-type"}, "learning": {"gamma": 25.0, "q_cutoff_hz": None}})
    np.testing.assert_array_equal(result.mse, same.mse)
    assert result.spec["scheme"] == {"family": TOY.name, "mode": "ilc"}
    assert result.axes["x"].design["family"] == TOY.name
    condition = analyse(SPEC)["axes"]["x"]["condition"]
    assert condition["map"] == "I - GL" and condition["converges"]


def test_the_catalog_lists_it_with_its_parameters(toy: None) -> None:
    (entry,) = [f for f in catalog()["families"] if f["family"] == TOY.name]
    assert entry["mode"] == "ilc" and entry["title"] == TOY.title
    assert entry["parameters"]["gamma"] == {
        "default": 20.0,
        "integer": False,
        "optional": False,
        "description": "the toy's learning gain",
    }


def test_its_parameters_are_validated_and_it_is_refused_once_unregistered() -> None:
    register(TOY)
    try:
        with pytest.raises(ValidationError, match="gamma"):
            run({**SPEC, "learning": {"gamma": -1.0}})
        with pytest.raises(ValidationError, match="mode 'ilc'"):
            run({**SPEC, "scheme": {"family": TOY.name, "mode": "rc"}})
    finally:
        unregister(TOY.name)
    with pytest.raises(ValidationError, match="family should be 'internal-model' or"):
        run(SPEC)
    assert TOY.name not in [f["family"] for f in catalog()["families"]]
