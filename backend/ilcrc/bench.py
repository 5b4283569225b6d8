"""`ilcrc bench` / bench/engine.py: engine speed against the baselines a user would otherwise pick,
measured in the same process; medians of `repeats` runs; ratios are baseline / ours.

- design: our Riccati solver (`ilcrc.engine.riccati.dlqr`) against `scipy.linalg.solve_discrete_are`
  on the same Section 3.1 augmented system (N p + n states); the baseline is skipped, and said so,
  where its cubic extrapolation from the last measured size exceeds `limit_s`;
- simulation: `run` (the lifted trial map) against `control.forced_response` on the same RC closed loop
  (trials x N samples, one continuous signal);
- `Stepper.step` latency (median, p99) of that RC design over 5 periods (at least 2000 samples), fed the
  first simulated period's error, and the peak traced memory of design + run.
"""

from __future__ import annotations

import argparse
import statistics
import time
import tracemalloc
from collections.abc import Callable

import numpy as np
from scipy import linalg

from .engine import design_axes, run
from .engine.closed_loop import close_loop
from .engine.design import Design, _ilc_augmented  # the §3.1 system, exactly as the design builds it
from .engine.internal_model import InternalModel
from .engine.plants import gantry_axis
from .engine.problem import AxisProblem
from .engine.riccati import dlqr
from .engine.stepper import Stepper

__all__ = ["main"]


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _dare_problem(n_samples: int) -> tuple[np.ndarray, ...]:
    plant = gantry_axis()
    aa, ba, *_ = _ilc_augmented(plant, InternalModel(n_samples, 1, "previous"))
    return aa, ba, np.eye(aa.shape[0]), np.eye(1)


def bench(sizes: list[int], repeats: int, limit_s: float, trials: int) -> None:
    scipy_last: tuple[int, float] | None = None
    print(f"{'N':>5} {'states':>6} {'ours DARE':>10} {'scipy DARE':>11} {'ratio':>7} "
          f"{'run ours':>9} {'forced_resp':>11} {'ratio':>7} {'step med':>9} {'step p99':>9} {'peak MB':>8}")
    for n in sizes:
        a, b, q, r = _dare_problem(n)
        ours = _median_time(lambda: dlqr(a, b, q, r), repeats)
        predicted = None if scipy_last is None else scipy_last[1] * (n / scipy_last[0]) ** 3
        if predicted is not None and predicted > limit_s:
            scipy_s, scipy_text, ratio_text = None, f"skip~{predicted:.0f}s", "-"
        else:
            scipy_s = _median_time(lambda: linalg.solve_discrete_are(a, b, q, r), max(1, repeats // 2))
            scipy_last = (n, scipy_s)
            scipy_text, ratio_text = f"{scipy_s:.3f}", f"{scipy_s / ours:.1f}x"
        spec = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "trials": trials,
                "samples": n, "axes": {"x": {}}}
        tracemalloc.start()
        result = run(spec)
        peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        sim_ours = statistics.median(run(spec).timings["simulate_s"] for _ in range(repeats))
        ((problem, des),) = design_axes(spec)
        sim_base, sim_ratio = _forced_response_time(problem, des, trials, sim_ours)
        lat = _step_latency(des, result.axes["x"].e[0])
        print(f"{n:>5} {a.shape[0]:>6} {ours:>10.3f} {scipy_text:>11} {ratio_text:>7} "
              f"{sim_ours:>9.3f} {sim_base:>11} {sim_ratio:>7} {lat[0] * 1e6:>8.1f}u {lat[1] * 1e6:>8.1f}u "
              f"{peak_mb:>8.1f}", flush=True)


def _forced_response_time(problem: AxisProblem, des: Design, trials: int, ours: float) -> tuple[str, str]:
    import control

    loop = close_loop(problem.true_plant, des.controller)
    if loop.order > 1200:
        return "skip", "-"
    sys = control.ss(loop.a, loop.bw, loop.c, loop.dw, problem.plant.dt)
    w = np.tile(np.hstack([problem.reference, problem.disturbance]), (trials, 1)).T
    t0 = time.perf_counter()
    control.forced_response(sys, U=w)
    base = time.perf_counter() - t0
    return f"{base:.3f}", f"{base / ours:.1f}x"


def _step_latency(des: Design, e: np.ndarray) -> tuple[float, float]:
    stepper = Stepper(des)
    times = []
    for i in range(max(2000, 5 * e.shape[0])):
        t0 = time.perf_counter()
        stepper.step(e[i % e.shape[0]])
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.percentile(times, 99))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 400, 800], help="samples per trial N")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--limit", type=float, default=120.0, help="skip a baseline predicted to exceed this (s)")
    parser.add_argument("--trials", type=int, default=200)


def run_from_args(args: argparse.Namespace) -> int:
    bench(args.sizes, args.repeats, args.limit, args.trials)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench/engine.py", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))
