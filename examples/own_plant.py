"""A plant of your own from python-control: a continuous mass-spring-damper, sampled by zero-order hold
at 100 Hz, tracked by ILC (two models, current error, Section 3.1); the designed closed loop comes back as
a control.StateSpace for python-control's own tools.

    python examples/own_plant.py --out figures/
"""

from __future__ import annotations

import argparse
from pathlib import Path

import control
import numpy as np

from ilcrc.engine import closed_loop_ss, design_axes, run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=50)
    parser.add_argument("--out", type=Path, default=Path("."), help="directory for the figures")
    args = parser.parse_args(argv)

    # m x'' + c x' + k x = u with m = 1 kg, c = 2 N s/m, k = 40 N/m; position out.
    plant = control.tf([1.0], [1.0, 2.0, 40.0])
    t = np.arange(200) * 0.01
    reference = (0.5 - 0.5 * np.cos(2 * np.pi * t / 2.0)).tolist()  # one smooth move and back in 2 s
    spec = {
        "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
        "plant": {"system": plant, "dt": 0.01},  # continuous: sampled by zero-order hold at dt
        "reference": reference,
        "weights": {"q1": 1.0, "q2": 0.01, "r": 1e-3},
        "trials": args.trials,
    }
    result = run(spec)
    print(result)
    print("the plant as stored:", result.spec["plant"])

    ((_, design),) = design_axes(spec)
    # Its slowest mode is Phi's at 50 Hz: the sampled plant has a zero near z = -1, so the design barely
    # moves that mode; the error hardly sees it, and the MSE falls regardless.
    print(design)
    loop = closed_loop_ss(design)  # states [x; c], inputs [r, d], outputs [y, u, e]
    print(f"closed loop: {loop.nstates} states, largest |pole| {np.max(np.abs(control.poles(loop))):.6f}")

    args.out.mkdir(parents=True, exist_ok=True)
    result.plot().savefig(args.out / "own_plant_mse.png", dpi=100)
    result.plot_trial(-1).savefig(args.out / "own_plant_last_trial.png", dpi=100)
    print(f"wrote {args.out / 'own_plant_mse.png'} and {args.out / 'own_plant_last_trial.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
