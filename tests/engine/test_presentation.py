"""A result and a design read well: one-line reprs, the notebook table, the figures (`engine/result.py`)."""

from __future__ import annotations

import subprocess
import sys

import matplotlib
import numpy as np
import pytest

import ilcrc
from ilcrc.engine import RunResult, design_axes, run

matplotlib.use("Agg")

SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 12, "samples": 40}


@pytest.fixture(autouse=True)
def _close_figures() -> object:
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture(scope="module")
def result() -> RunResult:
    return run({**SPEC, "axes": {"x": {}, "y": {}}})


def test_the_repr_is_one_line_with_scheme_axes_trials_and_mse(result: RunResult) -> None:
    text = repr(result)
    assert "\n" not in text and len(text) < 250
    for part in ("ilc-2-current", "axes x, y", "12 trials", f"{result.mse[0]:.3e}", f"{result.mse[-1]:.3e}"):
        assert part in text
    assert repr(result.axes["x"]).startswith("<AxisResult x: 12 trials of N=40")


def test_a_designs_repr_names_its_slowest_mode() -> None:
    ((_, design),) = design_axes({**SPEC, "axes": {"x": {}}})
    mode = design.slowest_mode()
    assert mode["abs"] == pytest.approx(np.max(np.abs(design.eigs)))
    assert mode["decay_trials"] == pytest.approx(mode["decay_samples"] / 40)
    text = repr(design)
    assert text.startswith("<Design ilc-2-current: plant n=7 m=1 p=1") and f"{mode['abs']:.6f}" in text
    assert "\n" not in text


def test_the_notebook_table_has_trials_1_10_and_the_last(result: RunResult) -> None:
    table = result._repr_html_()
    assert table.startswith("<table>") and table.count("<tr>") == 1 + 3  # header, trials 1, 10, 12
    assert f"<td>12</td><td>{result.mse[-1]:.3e}</td>" in table
    assert f"{result.axes['y'].mse[9]:.3e}" in table


def test_plot_draws_mse_per_trial_on_a_log_axis(result: RunResult) -> None:
    fig = result.plot()
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_xdata(), np.arange(1, 13))
    np.testing.assert_array_equal(line.get_ydata(), result.mse)
    per_axis = result.plot(per_axis=True).axes[0]
    assert [t.get_text() for t in per_axis.get_legend().get_texts()] == ["all axes", "axis x", "axis y"]


def test_plot_trial_draws_r_y_e_u_of_each_axis(result: RunResult) -> None:
    fig = result.plot_trial(0)
    assert len(fig.axes) == 3 * 2
    r_line, y_line = fig.axes[0].get_lines()
    np.testing.assert_array_equal(y_line.get_ydata(), result.axes["x"].y[0, :, 0])
    np.testing.assert_array_equal(r_line.get_ydata(), result.axes["x"].r[:, 0])
    assert fig.axes[0].get_title() == "axis x, trial 1"
    assert result.plot_trial(-1, axes=["y"]).axes[0].get_title() == "axis y, trial 12"
    with pytest.raises(IndexError):
        result.plot_trial(12)


def test_compare_draws_every_run_on_one_axis_with_a_legend(result: RunResult) -> None:
    other = run({**SPEC, "scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "axes": {"x": {}}})
    ax = ilcrc.compare([result, other]).axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["ilc-2-current", "rc-2-current"]
    named = ilcrc.compare({"mine": other}, title="one").axes[0]
    np.testing.assert_array_equal(named.get_lines()[0].get_ydata(), other.mse)
    assert named.get_title() == "one"
    with pytest.raises(ValueError):
        ilcrc.compare([])


def test_printing_a_result_draws_no_figure() -> None:
    """python-control (a core dependency) loads matplotlib with the engine; printing a result and its notebook
    table must still open no figure."""
    code = (
        "from ilcrc.engine import run; import matplotlib.pyplot as plt; "
        "r = run({'scheme': {'mode': 'rc', 'models': 1, 'error_path': 'current'}, 'trials': 2, 'samples': 20}); "
        "repr(r); r._repr_html_(); print(plt.get_fignums())"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
