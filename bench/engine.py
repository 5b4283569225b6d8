"""Engine speed against the baselines a user would otherwise pick, measured in the same process; medians of
`repeats` runs; ratios are baseline / ours.

    .venv/bin/python bench/engine.py --sizes 200 400      (or `ilcrc bench --sizes 200 400` in a checkout)

Per N (gantry X axis, default weights):
- design of each of the seven variants (every Riccati equation of it, gains, controller assembly) with
  our solver, cold and on a re-tune (q1 doubled: the estimator's solution is reused), and with
  `scipy.linalg.solve_discrete_are` through the same design code (`design(..., solver=scipy_dlqr)`); a
  baseline predicted (cubic in N, from the last size measured) to exceed `limit_s` is skipped, and said so;
- the `trials`-trial simulation of the Section 3.2 RC loop (`run`'s simulate time) against
  `control.forced_response` on the same closed loop as one continuous signal (skipped the same way);
- `Stepper.step` latency (median, p99) of that design over at least 2000 samples, fed the first
  simulated period's error, and the peak traced memory of a cold design + run;
- design + `trials` trials of every variant, cold (no Riccati solution remembered) and warm, split into
  design and simulation, beside the textbook pipeline (that variant's scipy design + forced_response of its
  closed loop) and the ratio, all measured in this run;
- at N = 200, the designs alone of the seven variants on three axes, cold, against their scipy designs;
- at N = 200, `ilcrc reproduce`-sized work (seven variants, three axes) against scipy designs +
  forced_response of every axis (one continuous signal each: no ILC resets, which favours the baseline).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
import tracemalloc
from collections.abc import Callable
from functools import partial
from typing import Any

import control
import numpy as np

from ilcrc.engine import VARIANTS, design_axes, run, solutions
from ilcrc.engine.closed_loop import close_loop
from ilcrc.engine.controller import Design
from ilcrc.engine.design import design
from ilcrc.engine.problem import AxisProblem
from ilcrc.engine.riccati import scipy_dlqr
from ilcrc.engine.spec import Scheme
from ilcrc.engine.stepper import Stepper

__all__ = ["bench", "main"]


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _spec(scheme: Scheme, n_samples: int, trials: int) -> dict[str, Any]:
    return {"scheme": scheme.model_dump(), "samples": n_samples, "trials": trials, "axes": {"x": {}}}


class _Baseline:
    """Times a baseline unless its cubic extrapolation from the last measured size exceeds the limit; a
    baseline already timed at this size is not timed again."""

    def __init__(self, limit_s: float, repeats: int) -> None:
        self.limit_s, self.repeats = limit_s, repeats
        self.last: dict[str, tuple[int, float]] = {}

    def time(self, name: str, n: int, fn: Callable[[], object]) -> tuple[float | None, str]:
        if self.limit_s <= 0:
            return None, "skipped"
        if name in self.last:
            n0, t0 = self.last[name]
            if n0 == n:
                return t0, f"{t0:.3f}"
            predicted = t0 * (n / n0) ** 3
            if predicted > self.limit_s:
                return None, f"skip~{predicted:.0f}s"
        seconds = _median_time(fn, self.repeats)
        self.last[name] = (n, seconds)
        return seconds, f"{seconds:.3f}"


def _ratio(base: float | None, ours: float) -> str:
    return "-" if base is None else f"{base / ours:.1f}x"


def _cold_and_retuned(args: tuple, repeats: int) -> tuple[float, float]:
    """Medians of a cold design (nothing remembered) and of the next try with q1 doubled, which reuses
    every Riccati solution that q1 does not enter (the estimators)."""
    scheme, plant, n, weights, observer = args
    retuned = weights.model_copy(update={"q1": 2.0 * weights.q1})
    cold, again = [], []
    for _ in range(repeats):
        solutions.forget()
        t0 = time.perf_counter()
        design(*args)
        t1 = time.perf_counter()
        design(scheme, plant, n, retuned, observer)
        cold.append(t1 - t0)
        again.append(time.perf_counter() - t1)
    return statistics.median(cold), statistics.median(again)


def _design_table(n: int, repeats: int, baseline: _Baseline) -> dict[str, tuple[float, float | None]]:
    print(f"{'variant':<16} {'ours s':>8} {'re-tune s':>10} {'scipy s':>10} {'ratio':>7}  solvers")
    times = {}
    for variant in VARIANTS:
        ((problem, des),) = design_axes(_spec(variant.scheme, n, 1))
        args = (problem.scheme, problem.plant, n, problem.weights, problem.observer)
        ours, retune = _cold_and_retuned(args, repeats)
        base, base_text = baseline.time(variant.scheme.key, n, partial(design, *args, solver=scipy_dlqr))
        solvers = ",".join(f"{k}:{s.solver}" for k, s in des.lqr.items())
        print(
            f"{variant.scheme.key:<16} {ours:>8.3f} {retune:>10.3f} {base_text:>10} {_ratio(base, ours):>7}  {solvers}",
            flush=True,
        )
        times[variant.scheme.key] = (ours, base)
    return times


def _simulation_row(n: int, repeats: int, trials: int, baseline: _Baseline) -> None:
    """Prints the RC simulation against forced_response, the step latency and peak memory. The simulation
    caches nothing between runs (its trial map is built in every run and counts in its time), so it has no
    cold/warm difference; the peak memory is that of a cold design (no Riccati solution remembered) and its
    run, as tracemalloc sees it."""
    scheme = Scheme(mode="rc", models=2, error_path="current")
    spec = _spec(scheme, n, trials)
    solutions.forget()
    tracemalloc.start()
    result = run(spec)
    peak_mb = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    ours = statistics.median(run(spec).timings["simulate_s"] for _ in range(repeats))
    ((problem, des),) = design_axes(spec)
    base, base_text = baseline.time(f"forced_response {scheme.key}", n, lambda: _forced_response(problem, des, trials))
    median, p99 = _step_latency(des, result.axes["x"].e[0])
    base_text += "" if base is None else " s"
    print(
        f"simulation, rc-2-current, {trials} periods (trial map + trials): ours {ours:.4f} s, forced_response "
        f"{base_text} ({_ratio(base, ours)}); step median {median * 1e6:.1f} us, p99 {p99 * 1e6:.1f} us; "
        f"peak memory of a cold design + run {peak_mb:.0f} MB",
        flush=True,
    )


def _forced_response(problem: AxisProblem, des: Design, trials: int) -> None:
    loop = close_loop(problem.true_plant, des.controller)
    sys = control.ss(loop.a, loop.bw, loop.c, loop.dw, problem.plant.dt)
    w = np.tile(np.hstack([problem.reference, problem.disturbance]), (trials, 1)).T
    control.forced_response(sys, U=w)


def _step_latency(des: Design, e: np.ndarray) -> tuple[float, float]:
    stepper = Stepper(des)
    times = []
    for i in range(max(2000, 5 * e.shape[0])):
        t0 = time.perf_counter()
        stepper.step(e[i % e.shape[0]])
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), float(np.percentile(times, 99))


def _variant_rows(n: int, repeats: int, trials: int, design_times: dict, baseline: _Baseline) -> None:
    """Per variant, design + `trials` trials cold (no Riccati solution remembered) and warm (the same spec
    again), each with its split into design and simulation, beside the textbook pipeline: that variant's
    scipy design (from the design table) + `control.forced_response` of its closed loop, one continuous
    signal (skipped where either is predicted to exceed the limit)."""
    print(
        f"design + {trials} trials, per variant: ours cold / warm (design + trials), textbook = scipy + forced_response"
    )
    for variant in VARIANTS:
        spec = _spec(variant.scheme, n, trials)
        ((problem, des),) = design_axes(spec)
        forced, _ = baseline.time(
            f"forced_response {variant.scheme.key}", n, partial(_forced_response, problem, des, trials)
        )
        base = design_times[variant.scheme.key][1]
        total = None if base is None or forced is None else base + forced
        cells = [f"peak RSS {_peak_rss_mb(spec):.0f} MB"]
        for cold in (True, False):
            runs = [_timed_run(spec, cold) for _ in range(repeats)]
            ours, design_s, simulate_s = (statistics.median(r[i] for r in runs) for i in range(3))
            cells.append(f"{ours:.3f} s ({design_s:.3f} + {simulate_s:.3f}) {_ratio(total, ours):>7}")
        text = "skipped (predicted over the limit)" if total is None else f"{total:.3f} s"
        print(f"{variant.scheme.key:<16} cold {cells[1]}  warm {cells[2]}  textbook {text}  {cells[0]}", flush=True)


def _peak_rss_mb(spec: dict[str, Any]) -> float:
    """Peak resident memory (VmHWM) of a fresh process that imports ilcrc and runs `spec` cold: what a user's
    process needs, numba's arrays included, which tracemalloc does not see. (Not getrusage's ru_maxrss: Linux
    carries that over from the forking parent, this benchmark's own peak.)"""
    code = (
        "import json, sys; from ilcrc.engine import run; run(json.loads(sys.argv[1])); "
        "print(next(line.split()[1] for line in open('/proc/self/status') if line.startswith('VmHWM:')))"
    )
    env = {k: v for k, v in os.environ.items() if k != solutions.ENV}
    out = subprocess.run(
        [sys.executable, "-c", code, json.dumps(spec)], capture_output=True, text=True, env=env, check=True
    )
    return int(out.stdout.split()[-1]) / 1024


def _timed_run(spec: dict[str, Any], cold: bool) -> tuple[float, float, float]:
    """(wall, design, simulation) seconds of one `run(spec)`; cold forgets every remembered Riccati solution."""
    if cold:
        solutions.forget()
    t0 = time.perf_counter()
    timings = run(spec).timings
    return time.perf_counter() - t0, timings["design_s"], timings["simulate_s"]


def _reproduce_row(repeats: int, trials: int, baseline: _Baseline) -> None:
    """`ilcrc reproduce`-sized work at the rig's N = 200: the seven variants on the three gantry axes."""
    specs = [{"scheme": v.scheme.model_dump(), "trials": trials} for v in VARIANTS]

    def ours() -> None:
        solutions.forget()
        for spec in specs:
            run(spec)

    def with_baselines() -> None:
        for spec in specs:
            designed = design_axes(spec, solver=scipy_dlqr)  # one scipy design, shared by the three axes
            for problem, des in designed:
                _forced_response(problem, des, trials)

    mine = _median_time(ours, repeats)
    base, base_text = baseline.time("reproduce", 200, with_baselines)
    base_text += "" if base is None else " s"
    print(
        f"7 variants x 3 axes x {trials} trials (N = 200): ours {mine:.3f} s, scipy designs + forced_response "
        f"{base_text} ({_ratio(base, mine)})",
        flush=True,
    )


def _seven_designs_row(repeats: int, baseline: _Baseline) -> None:
    """The designs alone of `ilcrc reproduce`'s work at N = 200 (seven variants, three axes; axes with equal
    inputs share a design, variants share remembered solutions), cold: nothing remembered at the start."""
    specs = [{"scheme": v.scheme.model_dump()} for v in VARIANTS]

    def ours() -> None:
        solutions.forget()
        for spec in specs:
            design_axes(spec)

    mine = _median_time(ours, repeats)
    base, base_text = baseline.time("seven designs", 200, lambda: [design_axes(s, solver=scipy_dlqr) for s in specs])
    base_text += "" if base is None else " s"
    print(
        f"designs of 7 variants x 3 axes (N = 200), cold: ours {mine:.3f} s, scipy designs {base_text} "
        f"({_ratio(base, mine)})",
        flush=True,
    )


def bench(sizes: list[int], repeats: int, baseline_repeats: int, limit_s: float, trials: int) -> None:
    os.environ.pop(solutions.ENV, None)  # cold designs: nothing from a solution store on disk
    baseline = _Baseline(limit_s, baseline_repeats)
    print(f"medians of {repeats} runs (baselines: {baseline_repeats}); ratio = baseline / ours")
    for n in sizes:
        print(f"\nN = {n}")
        design_times = _design_table(n, repeats, baseline)
        _simulation_row(n, repeats, trials, baseline)
        _variant_rows(n, repeats, trials, design_times, baseline)
        if n == 200:
            _seven_designs_row(repeats, baseline)
            _reproduce_row(repeats, trials, baseline)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 400, 800, 2000], help="samples per trial N")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--baseline-repeats", type=int, default=5)
    parser.add_argument(
        "--limit",
        type=float,
        default=120.0,
        help="skip a baseline predicted to exceed this (s); 0 skips every baseline",
    )
    parser.add_argument("--trials", type=int, default=200)


def run_from_args(args: argparse.Namespace) -> int:
    if min(args.repeats, args.baseline_repeats) < 1:
        raise SystemExit("ilcrc bench: --repeats and --baseline-repeats must be at least 1")
    bench(args.sizes, args.repeats, args.baseline_repeats, args.limit, args.trials)
    return 0


def main(argv: list[str] | None = None, prog: str = "bench/engine.py") -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.splitlines()[0])
    add_arguments(parser)
    return run_from_args(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
