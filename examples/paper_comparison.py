"""The paper's comparison in ten lines: the seven variants of Figures 15-21 on the gantry's x axis, in lab
conditions (30 % more gain than the model, 10 um noise), their MSE per trial on one axis.

    python examples/paper_comparison.py --trials 100 --out figures/
"""

from __future__ import annotations

import argparse
from pathlib import Path

import ilcrc
from ilcrc.engine import VARIANTS, run
from ilcrc.engine.defaults import LAB_CONDITIONS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--out", type=Path, default=Path("."), help="directory for the figure")
    args = parser.parse_args(argv)

    results = {}
    for variant in VARIANTS:  # each with its documented default weights
        spec = {"scheme": variant.scheme.model_dump(), "trials": args.trials, "axes": {"x": {}}, **LAB_CONDITIONS}
        results[f"Fig. {variant.figure}: {variant.title}"] = result = run(spec)
        print(result)
    fig = ilcrc.compare(results, title="The seven variants in lab conditions (gantry x axis)")
    fig.set_size_inches(9, 5)
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out / "paper_comparison.png", dpi=100)
    print(f"wrote {args.out / 'paper_comparison.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
