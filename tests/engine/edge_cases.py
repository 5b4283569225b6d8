"""Strategies for the edges of the input space (issue 27), shared by the engine's search (`test_edges`) and the
API's (`tests/service/test_api_edges.py`): plants that are unstable or non-minimum phase, with poles and zeros on
the unit circle and relative degree 0 to 3, coupled 2 x 2 plants, weights and parameters from 1e-12 to 1e12."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from ilcrc.engine.baselines import registered

from .cases import SCHEMES

__all__ = ["baseline_specs", "paper_specs", "transfer_functions", "two_by_two", "weight"]

weight = st.floats(-12.0, 12.0).map(lambda x: float(10.0**x))
on_circle = st.sampled_from([1.0, -1.0])


@st.composite
def transfer_functions(draw: st.DrawFn) -> tuple[list[float], list[float]]:
    """num, den of order 1-3 with poles inside, outside and on the unit circle, zeros likewise (non-minimum
    phase too), relative degree 0-3."""
    order = draw(st.integers(1, 3))
    poles: list[complex] = []
    if order >= 2 and draw(st.booleans()):  # a complex pair, on the circle or off it
        radius = draw(st.one_of(st.just(1.0), st.floats(0.3, 1.3)))
        theta = draw(st.floats(0.05, 3.1))
        poles += [radius * np.exp(1j * theta), radius * np.exp(-1j * theta)]
    poles += [draw(st.one_of(on_circle, st.floats(-1.4, 1.4))) for _ in range(order - len(poles))]
    degree = draw(st.integers(0, order))
    zeros = [draw(st.one_of(on_circle, st.floats(-2.0, 2.0))) for _ in range(order - degree)]
    gain = draw(st.floats(0.05, 2.0))
    num = (gain * np.real(np.poly(zeros))).tolist() if zeros else [gain]
    return num, np.real(np.poly(poles)).tolist()


@st.composite
def two_by_two(draw: st.DrawFn) -> dict:
    """A coupled 2 x 2 state-space plant, 2 states, with or without D."""
    entries = st.floats(-1.0, 1.0)
    a, b, c = ([[draw(entries) for _ in range(2)] for _ in range(2)] for _ in range(3))
    d = [[draw(entries) for _ in range(2)] for _ in range(2)] if draw(st.booleans()) else [[0.0, 0.0], [0.0, 0.0]]
    return {"a": a, "b": b, "c": c, "d": d, "dt": 0.01}


def _reference(n: int, m: int) -> list:
    """sin^2 over the trial with the last samples at rest (condition (22)); m channels."""
    r = np.sin(np.pi * np.arange(n) / n) ** 2
    r[-4:] = 0.0
    return (r if m == 1 else np.column_stack([r, 0.5 * r])).tolist()


@st.composite
def paper_specs(draw: st.DrawFn) -> dict:
    """A paper variant (any scheme, sometimes a band-limited internal model) with weights at the edges."""
    mimo = draw(st.integers(0, 4)) == 0
    if mimo:
        plant, m, n = draw(two_by_two()), 2, draw(st.integers(10, 15))
    else:
        num, den = draw(transfer_functions())
        plant, m, n = {"num": num, "den": den, "dt": 0.01}, 1, draw(st.integers(10, 48))
    spec = {
        "scheme": draw(st.sampled_from(SCHEMES)),
        "plant": plant,
        "reference": _reference(n, m),
        "trials": 3,
        "weights": {"q1": draw(weight), "q2": draw(weight), "r": draw(weight)},
    }
    if draw(st.booleans()):
        spec["observer"] = {"qo1": draw(weight), "qo2": draw(weight), "ro": draw(weight)}
    if draw(st.integers(0, 5)) == 0:
        spec["internal_model"] = {"harmonics": draw(st.integers(0, (n - 1) // 2))}
    return spec


@st.composite
def baseline_specs(draw: st.DrawFn) -> dict:
    """A classical family with its parameters at the edges, on a SISO plant, N up to 200."""
    family = draw(st.sampled_from([f.name for f in registered()]))
    num, den = draw(transfer_functions())
    n = draw(st.integers(10, 200))
    gain = st.floats(-3.0, 3.0).map(lambda x: float(10.0**x))
    learning: dict = {
        "p-type": {"gamma": draw(gain)},
        "phase-lead": {"gamma": draw(gain), "lead": draw(st.integers(0, 5)), "q_cutoff_hz": None},
        "gradient": {"beta": draw(gain)},
        "norm-optimal": {"q": draw(weight), "r": draw(weight)},
        "inverse": {"beta": draw(st.floats(0.1, 1.0)), "regularisation": draw(st.one_of(st.just(0.0), weight))},
        "plug-in-rc": {"gamma": draw(st.floats(0.05, 1.0)), "lead": draw(st.integers(0, 5)), "q_cutoff_hz": None},
    }[family]
    return {
        "scheme": {"family": family},
        "learning": learning,
        "plant": {"num": num, "den": den, "dt": 0.01},
        "reference": _reference(n, 1),
        "trials": 4,
    }
