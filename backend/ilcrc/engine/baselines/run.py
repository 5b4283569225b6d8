"""`run_baseline(spec)`: the baseline family's design (its learning matrices or controller and its convergence
condition, reported before it runs) and its trials, in the layout of every run (`result.RunResult`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ... import __version__
from ..closed_loop import close_loop
from ..delay_lines import delay_line_map
from ..errors import Cancelled, SimulationError
from ..problem import AxisProblem, resolve
from ..result import AxisResult, RunResult
from ..simulate import loop_map
from ..spec import RunSpec
from . import laws, lifted_ilc, plug_in_rc
from .qfilter import fir, lifted_q
from .spec import BaselineScheme, LearningSpec, PlugInRc, PType

__all__ = ["analyse_baseline", "design_baseline", "run_baseline"]

Progress = Callable[[int, int, float], None]


def design_baseline(problem: AxisProblem, learning: LearningSpec) -> dict[str, Any]:
    """What one axis's trials need, with `condition` (rho and norm of the map the family iterates) and the
    design's time."""
    t0 = time.perf_counter()
    scheme = problem.scheme
    assert isinstance(scheme, BaselineScheme)  # resolve() made the problem from a baseline spec
    plant, n = problem.plant, problem.n_samples
    if isinstance(learning, PlugInRc):
        controller, fb = plug_in_rc.plug_in_controller(plant, n, learning)
        out: dict[str, Any] = {
            "controller": controller,
            "condition": plug_in_rc.condition(plant, controller, fb, learning),
        }
    else:
        lifted = lifted_ilc.lift(plant, n)
        learn = laws.learning_matrix(scheme.family, learning, lifted)
        q = None
        if isinstance(learning, PType) and learning.q_cutoff_hz is not None:
            q = lifted_q(fir(learning.q_cutoff_hz, plant.dt), n - lifted.degree, plant.p)
        out = {"lifted": lifted, "learn": learn, "q": q, "condition": laws.condition(lifted, learn, q)}
    return out | {"design_s": time.perf_counter() - t0}


def analyse_baseline(spec: RunSpec) -> dict[str, Any]:
    """`analysis.analyse` for a baseline family: per axis its scheme, N and convergence condition."""
    assert spec.learning is not None  # RunSpec fills in the family's defaults
    return {
        "axes": {
            problem.name: {
                "scheme": spec.scheme.model_dump(),
                "n_samples": problem.n_samples,
                "condition": design_baseline(problem, spec.learning)["condition"],
            }
            for problem in resolve(spec)
        }
    }


def run_baseline(
    spec: RunSpec, *, progress: Progress | None = None, should_stop: Callable[[], bool] | None = None
) -> RunResult:
    """Design and simulate a baseline spec: lifted ILC trials with reset, or the plug-in RC's periods without.
    Axes with the same plant share a design. progress and should_stop as for `engine.run.run`."""
    assert spec.learning is not None  # RunSpec fills in the family's defaults
    from ..run import _plant_key, white_noise

    t0 = time.perf_counter()
    problems = resolve(spec)
    designs: dict[bytes, dict[str, Any]] = {}
    for problem in problems:
        if _plant_key(problem.plant) not in designs:
            designs[_plant_key(problem.plant)] = design_baseline(problem, spec.learning)
    t1 = time.perf_counter()
    signals = []
    maps: dict[bytes, Any] = {}  # axes with the same design and simulated plant share a trial map
    for problem in problems:
        des = designs[_plant_key(problem.plant)]
        noise = white_noise(problem, spec.trials) if problem.noise_std > 0 else None
        if should_stop is not None and should_stop():
            raise Cancelled(f"stopped before axis {problem.name}")
        try:
            signals.append(_simulate(problem, des, noise, spec.trials, maps))
        except SimulationError as exc:
            raise SimulationError(f"axes.{problem.name}", exc.message) from None
    t2 = time.perf_counter()
    if progress is not None:
        errors = np.concatenate([e for _, _, e in signals], axis=2)
        for k, mse in enumerate(np.mean(errors**2, axis=(1, 2))):
            progress(k + 1, spec.trials, float(mse))
    axes = {
        problem.name: AxisResult(
            name=problem.name,
            dt=problem.plant.dt,
            r=problem.reference,
            y=y,
            u=u,
            e=e,
            design=_design_info(spec, designs[_plant_key(problem.plant)]),
            unseen=designs[_plant_key(problem.plant)]["lifted"].degree if spec.scheme.mode == "ilc" else 0,
        )
        for problem, (y, u, e) in zip(problems, signals, strict=True)
    }
    return RunResult(
        spec=spec.model_dump(mode="json", exclude_none=True),
        axes=axes,
        timings={"design_s": t1 - t0, "simulate_s": t2 - t1},
        engine_version=__version__,
    )


def _simulate(
    problem: AxisProblem, des: dict[str, Any], noise: np.ndarray | None, trials: int, maps: dict[bytes, Any]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """y, u, e of every trial (ILC) or period (RC); `maps` caches the simulated plant's lifted G or loop map."""
    from ..run import _plant_key

    n = problem.n_samples
    key = b"%d%d" % (id(des), noise is not None) + _plant_key(problem.true_plant)
    if "controller" not in des:
        if key not in maps:
            maps[key] = lifted_ilc.lift(problem.true_plant, n).g
        return lifted_ilc.trials(
            maps[key], des["lifted"], des["learn"], des["q"], problem.reference, problem.disturbance, noise, trials
        )
    loop = close_loop(problem.true_plant, des["controller"])
    if key not in maps:
        maps[key] = delay_line_map(loop, n, ilc=False) or loop_map(loop, n, ilc=False, noise=noise is not None)
    lifted = maps[key]
    tmap = lifted.with_input(np.hstack([problem.reference, problem.disturbance]))
    state = np.zeros(lifted.carried.size)
    out = np.empty((trials, n, lifted.q))
    for k in range(trials):
        out[k], state = tmap.advance(state, None if noise is None else noise[k])
    y, u, e = loop.split(out)
    return y, u, e


def _design_info(spec: RunSpec, des: dict[str, Any]) -> dict[str, Any]:
    assert isinstance(spec.scheme, BaselineScheme)
    return {
        "family": spec.scheme.family,
        "condition": des["condition"],
        "design_s": des["design_s"],
        "simulation": "lifted" if "controller" not in des else "lifted periods",
    }
