"""MIMO design speed (issue 27): a 2x2 plant's designs against scipy's DARE and python-control's `dlqr` on the
same Riccati equations, measured in the same process; medians of `repeats` runs.

    .venv/bin/python bench/mimo.py --sizes 50 200 --sweep 30 40 50 60 70 --baseline-repeats 1

The plant is two gantry axes (`gantry_axis`, 7 states each) whose inputs are coupled (each drive pushes the
other axis with a tenth of its force): m = p = 2, two delay lines in every augmented system. Per variant and N:
- ours: the cold design (`design_axes`, every Riccati solution forgotten first), the solver of each equation;
- scipy: the same design code with `scipy_dlqr` (`scipy.linalg.solve_discrete_are` and the gain);
- control.dlqr: python-control's `dlqr` on the equations that design solves, one after the other.
The sweep times our cold design of RC-2 current error (the issue's reproduction) at more N, with the ratio
of each N's time to the previous one's (the target: N + 10 never 10x N).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import control
import numpy as np
from scipy.linalg import block_diag

from ilcrc.engine import VARIANTS, design_axes, solutions
from ilcrc.engine.plants import gantry_axis
from ilcrc.engine.riccati import LqrSolution, dlqr, scipy_dlqr

__all__ = ["main"]

COUPLING = 0.1
"""The share of each drive's force that reaches the other axis."""


def _plant() -> dict[str, Any]:
    axis = gantry_axis()
    b = block_diag(axis.b, axis.b)
    b[: axis.n, 1:] += COUPLING * axis.b
    b[axis.n :, :1] += COUPLING * axis.b
    parts = {"a": block_diag(axis.a, axis.a), "b": b, "c": block_diag(axis.c, axis.c), "d": np.zeros((2, 2))}
    return {name: value.tolist() for name, value in parts.items()} | {"dt": axis.dt}


def _spec(scheme: dict[str, Any], n: int) -> dict[str, Any]:
    t = np.arange(n) / n
    reference = np.column_stack([np.sin(np.pi * t) ** 2, 0.5 * np.sin(2 * np.pi * t) * np.sin(np.pi * t)])
    return {"scheme": scheme, "plant": _plant(), "reference": reference.tolist()}


def _median(fn: Callable[[], object], repeats: int) -> float:
    return statistics.median(_seconds(fn) for _ in range(repeats))


def _seconds(fn: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _cold(spec: dict[str, Any]) -> None:
    solutions.forget()
    design_axes(spec)


def _equations(spec: dict[str, Any]) -> tuple[list[tuple[np.ndarray, ...]], list[str]]:
    """The (A, B, Q, R) that the design of `spec` solves, and which of our methods answered each."""
    seen: list[tuple[np.ndarray, ...]] = []

    def recording(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray) -> LqrSolution:
        seen.append((a, b, q, r))
        return dlqr(a, b, q, r)

    solutions.forget()
    ((_, des),) = design_axes(spec, solver=recording)
    return seen, [f"{name}:{solution.solver}" for name, solution in des.lqr.items()]


def _table(sizes: list[int], repeats: int, baseline_repeats: int, keys: list[str] | None) -> None:
    head = (
        f"{'variant':<16} {'N':>5} {'states':>6} {'ours s':>8} {'scipy s':>8} {'ratio':>6} {'dlqr s':>8} {'ratio':>6}"
    )
    print(head + "  solvers")
    for variant in VARIANTS:
        if keys is not None and variant.scheme.key not in keys:
            continue
        for n in sizes:
            spec = _spec(variant.scheme.model_dump(), n) | {"samples": n}
            equations, solvers = _equations(spec)
            ours = _median(lambda spec=spec: _cold(spec), repeats)
            scipy_s = _median(lambda spec=spec: design_axes(spec, solver=scipy_dlqr), baseline_repeats)
            control_s = _median(lambda equations=equations: [control.dlqr(*eq) for eq in equations], baseline_repeats)
            print(
                f"{variant.scheme.key:<16} {n:>5} {equations[0][0].shape[0]:>6} {ours:>8.3f} {scipy_s:>8.3f} "
                f"{scipy_s / ours:>5.1f}x {control_s:>8.3f} {control_s / ours:>5.1f}x  {','.join(solvers)}",
                flush=True,
            )


def _sweep(sizes: list[int], repeats: int) -> None:
    scheme = {"mode": "rc", "models": 2, "error_path": "current"}
    print("\nrc-2-current, ours cold, by N (each against the previous N)")
    last = None
    for n in sizes:
        spec = _spec(scheme, n) | {"samples": n}
        ours = _median(lambda spec=spec: _cold(spec), repeats)
        step = "" if last is None else f"  {ours / last:.2f}x the previous"
        print(f"N = {n:>4}: {ours:.3f} s{step}", flush=True)
        last = ours


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench/mimo.py", description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 200], help="samples per trial N")
    parser.add_argument("--sweep", type=int, nargs="*", default=[30, 40, 50, 60, 70, 100])
    parser.add_argument("--variants", nargs="+", help="scheme keys (rc-2-current, ...); default every variant")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline-repeats", type=int, default=1)
    args = parser.parse_args(argv)
    if min(args.repeats, args.baseline_repeats) < 1:
        raise SystemExit("bench/mimo.py: --repeats and --baseline-repeats must be at least 1")
    print(f"medians of {args.repeats} runs (baselines: {args.baseline_repeats}); ratio = baseline / ours")
    _table(args.sizes, args.repeats, args.baseline_repeats, args.variants)
    _sweep(args.sweep, args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
