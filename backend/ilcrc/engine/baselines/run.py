"""`run_baseline(spec)`: the baseline family's design (its learning matrices or controller and its convergence
condition, reported before it runs) and its trials, in the layout of every run (`result.RunResult`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ...version import __version__
from ..closed_loop import close_loop
from ..delay_lines import delay_line_map
from ..errors import Cancelled, SimulationError
from ..problem import AxisProblem, RunProblem, plant_key, white_noise
from ..result import AxisResult, RunResult
from ..simulate import loop_map
from ..spec import BaselineScheme, RunSpec
from . import lifted_ilc
from .family import LiftedLaw, LoopLaw, family_of
from .learning import LearningSpec

__all__ = ["analyse_baseline", "design_baseline", "run_baseline"]

Progress = Callable[[int, int, float], None]


def design_baseline(problem: AxisProblem, learning: LearningSpec) -> tuple[LiftedLaw | LoopLaw, float]:
    """One axis's design by its family's builder (`family.Family.build`): the law its trials iterate, with its
    `condition` (rho and norm of the map the family iterates), and the design's time in seconds."""
    t0 = time.perf_counter()
    scheme = problem.scheme
    assert isinstance(scheme, BaselineScheme)  # resolve() made the problem from a baseline spec
    law = family_of(scheme.family).build(problem.plant, problem.n_samples, learning)
    return law, time.perf_counter() - t0


def analyse_baseline(resolved: RunProblem) -> dict[str, Any]:
    """`analysis.analyse` for a baseline family: per axis its scheme, N and convergence condition."""
    spec = resolved.spec
    assert spec.learning is not None  # RunSpec fills in the family's defaults
    return {
        "axes": {
            problem.name: {
                "scheme": spec.scheme.model_dump(),
                "n_samples": problem.n_samples,
                "condition": design_baseline(problem, spec.learning)[0].condition,
            }
            for problem in resolved.axes
        }
    }


def run_baseline(
    resolved: RunProblem, *, progress: Progress | None = None, should_stop: Callable[[], bool] | None = None
) -> RunResult:
    """Design and simulate a baseline spec: lifted ILC trials with reset, or the plug-in RC's periods without.
    Axes with the same plant share a design. progress and should_stop as for `engine.run.run`."""
    spec, problems = resolved.spec, resolved.axes
    assert spec.learning is not None  # RunSpec fills in the family's defaults
    t0 = time.perf_counter()
    designs: dict[bytes, tuple[LiftedLaw | LoopLaw, float]] = {}
    for problem in problems:
        if plant_key(problem.plant) not in designs:
            designs[plant_key(problem.plant)] = design_baseline(problem, spec.learning)
    t1 = time.perf_counter()
    signals = []
    maps: dict[bytes, Any] = {}  # axes with the same design and simulated plant share a trial map
    for problem in problems:
        des = designs[plant_key(problem.plant)]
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
            design=_design_info(spec, designs[plant_key(problem.plant)]),
            unseen=_unseen(designs[plant_key(problem.plant)][0]),
        )
        for problem, (y, u, e) in zip(problems, signals, strict=True)
    }
    return RunResult(
        spec=spec.normalised(),
        axes=axes,
        timings={"design_s": t1 - t0, "simulate_s": t2 - t1},
        engine_version=__version__,
    )


def _simulate(
    problem: AxisProblem,
    designed: tuple[LiftedLaw | LoopLaw, float],
    noise: np.ndarray | None,
    trials: int,
    maps: dict[bytes, Any],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """y, u, e of every trial (ILC) or period (RC); `maps` caches the simulated plant's lifted G or loop map."""
    n = problem.n_samples
    law = designed[0]
    key = b"%d%d" % (id(law), noise is not None) + plant_key(problem.true_plant)
    if isinstance(law, LiftedLaw):
        if key not in maps:
            maps[key] = lifted_ilc.lift(problem.true_plant, n).g
        return lifted_ilc.trials(
            maps[key], law.lifted, law.learn, law.q, problem.reference, problem.disturbance, noise, trials
        )
    loop = close_loop(problem.true_plant, law.controller)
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


def _design_info(spec: RunSpec, designed: tuple[LiftedLaw | LoopLaw, float]) -> dict[str, Any]:
    assert isinstance(spec.scheme, BaselineScheme)
    law, design_s = designed
    return {
        "family": spec.scheme.family,
        "condition": law.condition,
        "design_s": design_s,
        "simulation": "lifted" if isinstance(law, LiftedLaw) else "lifted periods",
    }


def _unseen(law: LiftedLaw | LoopLaw) -> int:
    """The last input samples of a trial that no error of it sees: a lifted family's relative degree (they stay
    0), none for a loop run without reset."""
    return law.lifted.degree if isinstance(law, LiftedLaw) else 0
