"""Measured trials (from a rig, through `ilcrc rig bridge` or a file) as a `RunResult` of the design's spec, so that
their metrics are computed by the same code as a simulated run's (`result.AxisResult`: MSE per trial and channel,
effort, peak).

Per trial and axis the signals come as arrays (N, channels): y (the measured outputs, m) and u (the inputs, p), and
optionally r (the reference, m: the design's when absent) and e (the error, m: r - y when absent). Given e without y,
y = r - e; given all three, e must be r - y (to 1e-9 of their size). Everything is checked against the design's
axes before anything is built: the axis names, N, m and p, finite values, and one reference for the whole run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..version import __version__
from .errors import EngineError
from .problem import AxisProblem
from .result import AxisResult, RunResult
from .run import prepare
from .spec import RunSpec

__all__ = ["SIGNALS", "MeasurementError", "axis_problems", "measured_result"]

SIGNALS = ("r", "y", "u", "e")
Trial = Mapping[str, Mapping[str, np.ndarray]]
"""One measured trial: per axis name, per signal name, an array (N, channels)."""


class MeasurementError(EngineError):
    """Measured signals that do not fit the design: `field` is trials.<k>.<axis>.<signal> (k 1-based) or the like."""


def axis_problems(spec: RunSpec | dict[str, Any]) -> list[AxisProblem]:
    """The spec's axes (name, plants, sample time, reference (N, m), ...) without designing them."""
    return prepare(spec).axes


def measured_result(spec: RunSpec | dict[str, Any], trials: Sequence[Trial], *, first: int = 1) -> RunResult:
    """The measured trials as a RunResult of `spec` (trial k of `trials` is the run's trial first + k, for the
    messages); MeasurementError naming the trial, axis and signal for anything that does not fit."""
    prepared = prepare(spec)
    problems = prepared.axes
    names = [p.name for p in problems]
    per_axis: dict[str, dict[str, list[np.ndarray]]] = {name: {s: [] for s in SIGNALS} for name in names}
    references: dict[str, np.ndarray] = {}
    for k, trial in enumerate(trials, start=first):
        unknown = sorted(set(trial) - set(names))
        if unknown or len(trial) < len(names):
            missing = sorted(set(names) - set(trial))
            what = f"unknown axes {unknown}" if unknown else f"missing axes {missing}"
            raise MeasurementError(f"trials.{k}", f"{what}: the design has axes {names}")
        for problem in problems:
            signals = _axis_trial(problem, trial[problem.name], f"trials.{k}.{problem.name}")
            first_r = references.setdefault(problem.name, signals["r"])
            if not np.array_equal(first_r, signals["r"]):
                raise MeasurementError(
                    f"trials.{k}.{problem.name}.r", f"differs from trial {first}'s: a run has one reference per axis"
                )
            for name in SIGNALS:
                per_axis[problem.name][name].append(signals[name])
    if not trials:
        raise MeasurementError("trials", "no trial: a measured run needs at least one")
    axes = {
        p.name: AxisResult(
            name=p.name,
            dt=p.plant.dt,
            r=references[p.name],
            y=np.stack(per_axis[p.name]["y"]),
            u=np.stack(per_axis[p.name]["u"]),
            e=np.stack(per_axis[p.name]["e"]),
        )
        for p in problems
    }
    return RunResult(spec=prepared.spec.normalised(), axes=axes, timings={}, engine_version=__version__)


def _axis_trial(problem: AxisProblem, given: Mapping[str, np.ndarray], where: str) -> dict[str, np.ndarray]:
    """r, y, u, e (N, channels) of one axis and trial, completed and checked."""
    n, m, p = problem.n_samples, problem.plant.m, problem.plant.p
    unknown = sorted(set(given) - set(SIGNALS))
    if unknown:
        raise MeasurementError(f"{where}.{unknown[0]}", f"is not a signal: give {', '.join(SIGNALS)}")
    out = {name: _checked(given[name], (n, p if name == "u" else m), f"{where}.{name}") for name in given}
    if "u" not in out:
        raise MeasurementError(f"{where}.u", "missing: a measured trial needs the inputs u")
    if "y" not in out and "e" not in out:
        raise MeasurementError(f"{where}.y", "missing: a measured trial needs y (or e, with r)")
    r = out.setdefault("r", problem.reference)
    if "y" not in out:
        out["y"] = r - out["e"]
    elif "e" not in out:
        out["e"] = r - out["y"]
    else:
        scale = max(float(np.max(np.abs(r))), float(np.max(np.abs(out["y"]))), 1e-300)
        worst = float(np.max(np.abs(out["e"] - (r - out["y"]))))
        if worst > 1e-9 * scale:
            raise MeasurementError(f"{where}.e", f"is not r - y (off by {worst:.3g}, r and y of size {scale:.3g})")
    return out


def _checked(values: np.ndarray, shape: tuple[int, int], where: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim == 1 and shape[1] == 1:
        array = array[:, None]
    if array.shape != shape:
        raise MeasurementError(
            where, f"has shape {array.shape} (samples, channels): the design has N = {shape[0]}, {shape[1]} channels"
        )
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        i, c = bad[0]
        raise MeasurementError(where, f"sample {i} of channel {c} is {array[i, c]}: every value must be finite")
    return array
