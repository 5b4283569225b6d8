"""Designs: separation of eigenvalues (31)/(37)/(41)/(49), and clear refusals when a design cannot be done."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from ilcrc.engine import DesignError, Scheme, SpecError, check_spec, design_axes, run
from ilcrc.engine.closed_loop import close_loop
from ilcrc.engine.design import weight_sizes
from ilcrc.engine.plants import gantry_axis

from .cases import SCHEMES, coupled_mimo, plant_spec, scheme_id


def _match(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance between two multisets of eigenvalues under the best pairing."""
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
@pytest.mark.parametrize("plant", ["gantry", "mimo"])
def test_closed_loop_spectrum_is_feedback_union_estimator(scheme: dict, plant: str) -> None:
    spec = {"scheme": scheme, "samples": 24, "weights": {"q1": 1.0, "q2": 1.0, "r": 1.0}}
    if plant == "mimo":
        spec |= {"plant": plant_spec(coupled_mimo(feedthrough=True)), "reference": np.zeros((24, 2)).tolist()}
    else:
        spec |= {"axes": {"z": {}}}
    ((_, des),) = design_axes(spec)
    loop = close_loop(des.plant, des.controller)
    closed = np.linalg.eigvals(loop.a)
    union = np.concatenate([des.feedback_eigs, des.estimator_eigs])
    assert closed.size == union.size
    assert _match(closed, union) < 1e-6
    assert np.max(np.abs(des.feedback_eigs)) < 1.0  # the equivalent system is stabilised


def test_fewer_inputs_than_outputs_is_refused() -> None:
    b = np.array([[1.0], [0.5]])
    c = np.eye(2)
    plant = {"a": [[0.5, 0.1], [0.0, 0.4]], "b": b.tolist(), "c": c.tolist(), "d": [[0.0], [0.0]], "dt": 0.01}
    with pytest.raises(SpecError, match="p >= m"):
        run({"scheme": SCHEMES[0], "plant": plant, "reference": np.zeros((20, 2)).tolist(), "trials": 2})


def test_plant_zero_on_a_root_of_unity_is_refused() -> None:
    """A zero at z = -1 blocks the internal-model mode at z^N = 1 (N even): not stabilisable."""
    spec = {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "trials": 2,
        "plant": {"num": [0.1, 0.1], "den": [1.0, -0.5], "dt": 0.01},
        "reference": [0.0] * 20,
    }
    with pytest.raises(DesignError, match="cannot be designed") as info:
        run(spec)
    assert info.value.field == "plant" and "zero at z = -1" in info.value.message


def test_a_cancelled_pole_on_the_circle_is_refused_not_designed_with_a_rounding_spectrum() -> None:
    """z (z - 1) / (z - 1)^2: its zero at z = 1 sits on a pole of the internal model, so the estimator's pair is not
    detectable there. The SDA's H grew to 4.6e30 and certified a loop whose eigenvalues were rounding (0.9999998
    one way, 1.00008 transposed), and the design was returned; now the unbounded solution is refused."""
    spec = {
        "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
        "plant": {"num": [1.0, -1.0, 0.0], "den": [1.0, -2.0, 1.0], "dt": 0.01},
        "reference": [0.0] * 10,
    }
    with pytest.raises(DesignError) as info:
        design_axes(spec)
    assert info.value.field == "plant" and "zero at z = 1" in info.value.message


@pytest.mark.parametrize("models", [2, 1])
def test_an_internal_model_weight_at_rounding_beside_the_plant_s_is_named_as_the_cause(models: int) -> None:
    """q1/q2 = 1e-12 leaves RC's internal-model poles within rounding of |z| = 1 (no solver certifies the loop);
    the error names that ratio under weights.q1, not a plant zero or pole the gantry does not have."""
    scheme = {"mode": "rc", "models": models, "error_path": "current"}
    with pytest.raises(DesignError) as info:
        design_axes({"scheme": scheme, "axes": {"x": {}}, "weights": {"q1": 1.0, "q2": 1e12, "r": 1.0}})
    assert info.value.field == "weights.q1"
    assert "q1/q2 = 1e-12" in info.value.message and "z^N = 1 blocks" not in info.value.message


def test_weight_vector_of_the_wrong_length_names_the_field() -> None:
    spec = {"scheme": SCHEMES[0], "weights": {"q1": [1.0, 2.0], "q2": 1.0, "r": 1.0}, "axes": {"x": {}}}
    with pytest.raises(DesignError) as info:
        run(spec)
    assert info.value.field == "weights.q1"
    assert "needs 1 or 200" in info.value.message


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_check_spec_refuses_wrong_weight_lengths_without_designing(scheme: dict) -> None:
    """check_spec (the API's edge) finds what no design could accept in microseconds, even at N = 2000,
    naming the field where the user set it; weights that fit pass."""
    sizes = weight_sizes(Scheme(**scheme), gantry_axis(), 2000)
    for name, size in sizes.items():
        group, field = name.split(".")
        good = {"q1": 1.0, "q2": 1.0, "r": 1.0} if group == "weights" else {}
        check_spec({"scheme": scheme, "samples": 2000, "axes": {"y": {group: {**good, field: [1.0] * size}}}})
        with pytest.raises(DesignError) as info:
            check_spec({"scheme": scheme, "samples": 2000, "axes": {"y": {group: {**good, field: [1.0] * (size + 1)}}}})
        assert info.value.field == f"axes.y.{name}"
    assert sizes["weights.q1"] == 2000 and ("observer.qo1" in sizes) == (scheme["models"] == 2)


@pytest.mark.parametrize("models", [1, 2])
def test_ilc_with_more_inputs_than_outputs_is_refused_rc_is_not(models: int) -> None:
    """I_p (x) Phi in the input space, seen through m < p outputs, is not detectable."""
    b = np.array([[1.0, 0.2], [0.0, 1.0]])
    plant = {"a": [[0.5, 0.0], [0.0, 0.4]], "b": b.tolist(), "c": [[1.0, 1.0]], "d": [[0.0, 0.0]], "dt": 0.01}
    spec = {
        "scheme": {"mode": "ilc", "models": models, "error_path": "current"},
        "plant": plant,
        "reference": np.sin(np.linspace(0, np.pi, 20)).tolist(),
        "trials": 3,
    }
    with pytest.raises(DesignError, match="ILC needs p = m"):
        run(spec)
    rc = run({**spec, "scheme": {"mode": "rc", "models": models, "error_path": "current"}})
    assert rc.axes["x"].u.shape == (3, 20, 2)
