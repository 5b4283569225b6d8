"""Sweeping q1 by hand: the weight on the internal model's states (cost (32), Q1 = q1 I) of RC with two
models (Section 3.2) on the gantry's x axis; a larger q1 learns faster, at the price of robustness.

    python examples/sweep_q1.py --out figures/
"""

from __future__ import annotations

import argparse
from pathlib import Path

import ilcrc
from ilcrc.engine import run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=60)
    parser.add_argument("--q1", type=float, nargs="+", default=[1.0, 10.0, 100.0, 1000.0])
    parser.add_argument("--out", type=Path, default=Path("."), help="directory for the figure")
    args = parser.parse_args(argv)

    results = {}
    for q1 in args.q1:
        spec = {
            "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
            "weights": {"q1": q1, "q2": 0.01, "r": 1.0},
            "trials": args.trials,
            "axes": {"x": {}},
        }
        results[f"q1 = {q1:g}"] = result = run(spec)
        print(f"q1 = {q1:<8g} MSE after {result.trials} periods {result.mse[-1]:.3e}")
    fig = ilcrc.compare(results, title="RC, two models: MSE per period against q1")
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "sweep_q1.png", dpi=100)
    print(f"wrote {args.out / 'sweep_q1.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
