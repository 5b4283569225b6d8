"""Where a cold design's time goes: the phases of its Riccati solvers under cProfile.

Usage: .venv/bin/python bench/design_profile.py --samples 800 --scheme ilc-2-current
Prints, summed over the variant's Riccati equations: for `riccati.spectral`, the poles, the eigenvectors
and the solve for X with its certificate; for the SDA (what the spectral route leaves to it), the
structured doublings, the doublings with G kept low rank and the dense doublings; then the residual
checks and the rest of the design (gains, controller assembly).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time

from ilcrc.engine import VARIANTS, parse_spec, solutions
from ilcrc.engine.design import design
from ilcrc.engine.problem import resolve


def _cumulative(stats: pstats.Stats, module: str, function: str) -> tuple[float, int]:
    """(cumulative seconds, calls) of `function` defined in a file whose path contains `module`."""
    seconds, calls = 0.0, 0
    for (path, _line, name), (_cc, ncalls, _tt, cum, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        if name == function and module in path:
            seconds, calls = seconds + cum, calls + ncalls
    return seconds, calls


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=800)
    parser.add_argument("--scheme", default="ilc-2-current", choices=[v.scheme.key for v in VARIANTS])
    args = parser.parse_args(argv)
    os.environ.pop(solutions.ENV, None)
    (variant,) = [v for v in VARIANTS if v.scheme.key == args.scheme]
    spec = {"scheme": variant.scheme.model_dump(), "samples": args.samples, "trials": 1, "axes": {"x": {}}}
    (problem,) = resolve(parse_spec(spec)).axes
    solutions.forget()
    profile = cProfile.Profile()
    t0 = time.perf_counter()
    profile.enable()
    designed = design(problem.scheme, problem.plant, args.samples, problem.weights, problem.observer)
    profile.disable()
    total = time.perf_counter() - t0
    stats = pstats.Stats(profile)
    poles, _ = _cumulative(stats, "riccati/spectral", "_poles")
    vectors, _ = _cumulative(stats, "riccati/spectral", "_eigenvectors")
    solution, _ = _cumulative(stats, "riccati/spectral", "_solution")
    spectral, _ = _cumulative(stats, "riccati/spectral", "solve")
    iterate, _ = _cumulative(stats, "riccati/structured", "_iterate")
    low_rank, _ = _cumulative(stats, "riccati/structured", "_low_rank_g")
    dense, _ = _cumulative(stats, "riccati/doubling", "doublings")
    residual, _ = _cumulative(stats, "riccati/dare", "residual")
    solvers = ", ".join(f"{name}: {sol.solver}" for name, sol in designed.lqr.items())
    print(f"{args.scheme}, N = {args.samples}: design {total:.2f} s ({solvers})")
    print(
        f"  spectral {spectral:.2f} s: poles {poles:.2f} s, eigenvectors {vectors:.2f} s, "
        f"X and certificate {solution:.2f} s"
    )
    print(
        f"  SDA: structured doublings {iterate - low_rank:.2f} s, low-rank-G doublings {low_rank - dense:.2f} s, "
        f"dense doublings {dense:.2f} s"
    )
    print(f"  residual checks {residual:.2f} s, rest {total - spectral - iterate - residual:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
