"""`run(spec)`: design every axis, then simulate its trials; the engine's one entry point."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from ..version import __version__
from .baselines.run import run_baseline
from .closed_loop import ClosedLoop, close_loop
from .controller import Design
from .delay_lines import DelayLineMap, delay_line_map, trials_together
from .design import design_checked
from .errors import Cancelled, SimulationError
from .lifted import relative_degree
from .problem import AxisProblem, RunProblem, plant_key, resolve, white_noise
from .result import AxisResult, RunResult
from .riccati import Solver, dlqr, solutions
from .rig.simulate import RigSimulation
from .simulate import LoopMap, check_bounded, loop_map
from .spec import RunSpec, parse_spec
from .threads import one_blas_thread

__all__ = ["Spec", "check_spec", "design_axes", "prepare", "run", "simulate_designs"]

Progress = Callable[[int, int, float], None]
Spec = RunProblem | RunSpec | dict[str, Any]
"""What `run` and `design_axes` take: a resolved problem as it is, a spec parsed and resolved first."""

_BLOCK_SAMPLES = 50_000
"""The linear simulation computes its trials in blocks of about this many samples (per axis), so that
`should_stop` is still polled every fraction of a second on long runs."""


def prepare(spec: Spec) -> RunProblem:
    """The resolved problem of `spec` (as it is when it is one): parse_spec, then `problem.resolve` with every
    check that needs no design (lengths, shapes, limits, p >= m, weight sizes): ValidationError or SpecError
    naming the field. Cheap (milliseconds): for an API's edge, which hands the problem on."""
    return spec if isinstance(spec, RunProblem) else resolve(parse_spec(spec))


def check_spec(spec: RunSpec | dict[str, Any]) -> RunSpec:
    """The validated spec of `prepare(spec)`."""
    return prepare(spec).spec


KEPT_SAMPLES = 1000
"""The largest N whose designs `design_axes` keeps after its call: a design and its trial maps take about 3 MB at
N = 200 and 19 MB at N = 500, growing as N^2 (some 300 MB at N = 2000, more than an idle worker should hold)."""


@dataclass
class _Kept:
    """The `dlqr` designs of the last `design_axes` in this process by `_design_key`, and the count of
    `solutions.forget()` they were made under: a run of the same design again (a sweep over noise seeds or trials,
    a re-run) neither designs nor makes its trial maps again. Those a new call does not use are dropped before it
    designs, so a process holds no more designs than while it ran one."""

    forgotten: int = -1
    designs: dict[bytes, Design] = field(default_factory=dict)


_last = _Kept()


@one_blas_thread
def design_axes(spec: Spec, *, solver: Solver = dlqr) -> list[tuple[AxisProblem, Design]]:
    """Each axis's problem with its design (Riccati equations by `solver`, as for `design`); axes with
    identical design inputs share one design, and a `dlqr` design of the last call is used again (`_last`)."""
    axes = prepare(spec).axes
    keys = [_design_key(problem) for problem in axes]
    forgotten = solutions.forgotten()
    kept = _last.designs if solver is dlqr and _last.forgotten == forgotten else {}
    designs = {key: kept[key] for key in keys if key in kept}
    _last.designs = {}
    for problem, key in zip(axes, keys, strict=True):
        if key not in designs:
            scheme, _, _ = problem.design_inputs()
            assert problem.diagonals is not None  # resolve() checked the weights of every paper axis
            designs[key] = design_checked(
                scheme, problem.plant, problem.n_samples, problem.diagonals, solver=solver, harmonics=problem.harmonics
            )
    if solver is dlqr:
        _last.forgotten = forgotten
        _last.designs = {key: des for key, des in designs.items() if des.n_samples <= KEPT_SAMPLES}
    return [(problem, designs[key]) for problem, key in zip(axes, keys, strict=True)]


@one_blas_thread
def run(
    spec: Spec,
    *,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> RunResult:
    """Design and simulate `spec`: ILC resets the plant between trials, RC runs one continuous signal.

    progress(k, trials, mse) is called after each trial with that trial's MSE (over every channel of
    every axis); should_stop() is polled before each trial and raises Cancelled when true.
    """
    problem = prepare(spec)
    if problem.spec.baseline:
        return run_baseline(problem, progress=progress, should_stop=should_stop)
    t0 = time.perf_counter()
    designed = design_axes(problem)
    return simulate_designs(problem.spec, designed, progress=progress, should_stop=should_stop, started=t0)


def simulate_designs(
    spec: RunSpec,
    designed: list[tuple[AxisProblem, Design]],
    *,
    progress: Progress | None = None,
    should_stop: Callable[[], bool] | None = None,
    started: float | None = None,
) -> RunResult:
    """Simulate the trials of `spec` with the designs `design_axes(spec)` gave (run's second half);
    `started` is when the design began (its time goes in the result's timings)."""
    t1 = time.perf_counter()
    t0 = t1 if started is None else started
    ilc = spec.scheme.mode == "ilc"
    noises = [white_noise(problem, spec.trials) if problem.noise_std > 0 else None for problem, _ in designed]
    sim: _LinearSimulation | RigSimulation
    if any(problem.rig is not None for problem, _ in designed):
        sim = RigSimulation(designed, spec.trials, noises, ilc=ilc)
    else:
        sim = _LinearSimulation(designed, spec.trials, noises, ilc=ilc)
    for k in range(spec.trials):
        if should_stop is not None and should_stop():
            raise Cancelled(f"stopped before trial {k + 1}")
        sim.advance(k)
        if progress is not None:
            errors = [out[k, :, -problem.plant.m :] for (problem, _), out in zip(designed, sim.outs, strict=True)]
            progress(k + 1, spec.trials, float(np.mean(np.concatenate(errors, axis=1) ** 2)))
    t2 = time.perf_counter()
    axes = {}
    for j, ((problem, des), out) in enumerate(zip(designed, sim.outs, strict=True)):
        m, p = problem.plant.m, problem.plant.p
        axes[problem.name] = AxisResult(
            name=problem.name,
            dt=problem.plant.dt,
            r=problem.reference,
            y=out[..., :m],
            u=out[..., m : m + p],
            e=out[..., m + p :],
            design={**_design_info(des), "simulation": sim.method(j)},
            rig=sim.rig_signals(j),
            unseen=relative_degree(problem.true_plant, problem.n_samples) if ilc else 0,
        )
    return RunResult(
        spec=spec.normalised(),
        axes=axes,
        timings={"design_s": t1 - t0, "simulate_s": t2 - t1},
        engine_version=__version__,
    )


class _LinearSimulation:
    """The linear loops by their trial maps (`delay_lines`, else `simulate`): `advance(k)` fills `outs`."""

    def __init__(
        self, designed: list[tuple[AxisProblem, Design]], trials: int, noises: list[np.ndarray | None], *, ilc: bool
    ) -> None:
        self.maps, self.states, self.outs, self.names = [], [], [], []
        self.noises = noises
        self.ready = 0  # trials computed so far
        for (problem, des), noise in zip(designed, noises, strict=True):
            key = b"%d" % (noise is not None) + plant_key(problem.true_plant)  # axes sharing a design share it
            if key not in des.trial_maps:
                loop = close_loop(problem.true_plant, des.controller)
                des.trial_maps[key] = _trial_map(loop, problem.n_samples, ilc, noise is not None)
            lifted = cast(DelayLineMap | LoopMap, des.trial_maps[key])
            self.maps.append(lifted.with_input(np.hstack([problem.reference, problem.disturbance])))
            self.states.append(np.zeros(lifted.carried.size))
            self.outs.append(np.empty((trials, problem.n_samples, lifted.q)))
            self.names.append(problem.name)

    def advance(self, k: int) -> None:
        """Trial k is ready in `outs`: the trials from k on are computed a block at a time (`_BLOCK_SAMPLES`)."""
        if k < self.ready:
            return
        end = min(len(self.outs[0]), k + max(1, _BLOCK_SAMPLES // self.outs[0].shape[1]))
        noises = [None if noise is None else noise[k:end] for noise in self.noises]
        for j, (outs, states) in enumerate(trials_together(self.maps, self.states, end - k, noises)):
            try:
                check_bounded(states, first=k)
            except SimulationError as exc:
                raise SimulationError(f"axes.{self.names[j]}", exc.message) from None
            self.outs[j][k:end], self.states[j] = outs, states[-1]
        self.ready = end

    def method(self, j: int) -> str:
        return self.maps[j].lifted.method

    def rig_signals(self, j: int) -> None:
        return None


def _trial_map(loop: ClosedLoop, n_samples: int, ilc: bool, noise: bool) -> DelayLineMap | LoopMap:
    """The delay-line map (O(N log N) a trial), or the dense lifted map where the loop has no delay lines
    coupled through a low-rank part."""
    return delay_line_map(loop, n_samples, ilc=ilc) or loop_map(loop, n_samples, ilc=ilc, noise=noise)


def _design_key(problem: AxisProblem) -> bytes:
    scheme, weights, observer = problem.design_inputs()
    text = scheme.key + weights.model_dump_json() + observer.model_dump_json() + f"H{problem.harmonics}"
    return text.encode() + b"%d" % problem.n_samples + plant_key(problem.plant)


def _design_info(des: Design) -> dict[str, Any]:
    """The design's solvers, their residuals, and |z| of its slowest closed-loop mode (from the poles the
    design holds already)."""
    return {
        "slowest_mode": float(np.max(np.abs(des.eigs))),
        "solvers": {name: sol.solver for name, sol in des.lqr.items()},
        "residuals": {name: sol.residual for name, sol in des.lqr.items()},
    }
