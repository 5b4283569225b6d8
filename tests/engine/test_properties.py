"""Hypothesis: random stable and unstable plants and random weights either give finite results or a
clear EngineError; never a silent NaN. Most examples must run to the end, so that the property cannot
hold merely because every example was refused."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ilcrc.engine import EngineError, run

from .cases import SCHEMES

coefficient = st.floats(-0.95, 0.95, allow_nan=False)
weight = st.floats(1e-3, 1e3, allow_nan=False)


@st.composite
def plants(draw: st.DrawFn) -> dict:
    order = draw(st.integers(1, 3))
    poles = [draw(st.floats(-1.3, 1.3)) for _ in range(order)]  # some outside the unit circle
    den = np.poly(poles).tolist()
    num = [draw(st.floats(0.05, 2.0))] + [draw(coefficient) for _ in range(draw(st.integers(0, order - 1)))]
    return {"num": num, "den": den, "dt": 0.01}


EXAMPLES = 25
outcomes: Counter[str] = Counter()


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
@given(
    plant=plants(),
    scheme=st.sampled_from(SCHEMES),
    q1=weight,
    q2=weight,
    r=weight,
    n=st.integers(10, 24),
)
def _finite_or_refused(plant, scheme, q1, q2, r, n) -> None:
    reference = np.sin(np.pi * np.arange(n) / n) ** 2
    reference[-2:] = 0.0
    spec = {
        "scheme": scheme,
        "plant": plant,
        "reference": reference.tolist(),
        "trials": 8,
        "weights": {"q1": q1, "q2": q2, "r": r},
    }
    try:
        result = run(spec)
    except EngineError as exc:
        assert exc.message  # a reason, not an empty error
        outcomes["refused"] += 1
        return
    assert np.all(np.isfinite(result.mse)) and np.all(np.isfinite(result.effort))
    axis = result.axes["x"]
    assert np.all(np.isfinite(axis.y)) and np.all(np.isfinite(axis.u))
    outcomes["ran"] += 1


@pytest.mark.slow
def test_random_plants_and_weights_never_give_silent_nan() -> None:
    outcomes.clear()
    _finite_or_refused()
    assert outcomes["ran"] >= EXAMPLES // 2, f"too few examples ran to the end: {dict(outcomes)}"
