"""A coupled 2x2 plant through the whole engine: design, simulation, analysis, every scheme."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import analyse, run, solutions
from ilcrc.engine.riccati import RESIDUAL_TOL, dlqr, spectral

from .cases import SCHEMES, coupled_mimo, plant_spec, riccati_problems, scheme_id


@pytest.mark.parametrize("scheme", SCHEMES, ids=scheme_id)
def test_coupled_two_by_two_plant_learns(scheme: dict) -> None:
    n = 40
    t = np.arange(n) / n
    reference = np.column_stack([np.sin(np.pi * t) ** 2, np.sin(2 * np.pi * t) * np.sin(np.pi * t)])
    spec = {
        "scheme": scheme,
        "trials": 60,
        "plant": plant_spec(coupled_mimo()),
        "reference": reference.tolist(),
        "weights": {"q1": 10.0, "q2": 0.1, "r": 1.0},
    }
    result = run(spec)
    axis = result.axes["x"]
    assert axis.mse_channels.shape == (60, 2) and axis.u.shape == (60, n, 2)
    assert result.mse[-1] < 1e-2 * result.mse[0]
    report = analyse(spec)["axes"]["x"]
    assert report["states"]["plant"] == 4
    assert np.array(report["h"]["gain"]).shape == (512,)


@pytest.mark.parametrize("samples", [30, 50])
def test_a_line_per_channel_is_left_to_the_doubling_at_once(samples: int) -> None:
    """Two channels give two delay lines: the spectral route (one line) says "not applicable" before any
    iteration (it used to count the second line as coupled states and iterate for seconds, or solve some of
    the equations and not others), and every equation is solved by the doubling within the tolerance."""
    spec = {
        "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
        "samples": samples,
        "axes": {"x": {"plant": plant_spec(coupled_mimo())}},
    }
    solutions.forget()
    problems = riccati_problems(spec)
    assert len(problems) == 2
    for a, b, q, r in problems:
        assert len(spectral.find_lines(a)) == 2 and spectral.DelayLineSystem.of(a, b, q, r) is None
        solution = dlqr(a, b, q, r)
        assert solution.solver.startswith("sda") and solution.residual <= RESIDUAL_TOL
