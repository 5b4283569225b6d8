"""Sweep the LQR weights of each of the seven variants on the gantry and pick the documented defaults.

Rule (docs/weights.md): r = 1 (only q1/r and q2/r matter). Each grid point is run twice: on the
nominal plant, and in "lab conditions": a true plant with 30 % more gain than the design model and
10 um (1e-5 m) measurement noise. A point is admissible when its nominal run learns (MSE at trial
200 below 1e-3 x trial 1 for ILC, below trial 1 for RC) and its lab run does not diverge (trial 200
below trial 1). Among those, the lowest lab MSE at trial 200 wins (fast learning that does not
amplify noise or lose stability under mismatch); within a factor 1.5 of it, the smallest q1.

    .venv/bin/python scripts/choose_weights.py        # prints one line per grid point, then the choice
"""

from __future__ import annotations

import itertools

from ilcrc.engine import VARIANTS, EngineError, run
from ilcrc.engine.defaults import LAB_CONDITIONS

Q1 = (0.1, 1.0, 10.0, 100.0, 1000.0)
Q2 = (0.01, 1.0)


def _final_over_first(spec: dict) -> tuple[float, float]:
    try:
        mse = run(spec).mse
    except EngineError:
        return float("inf"), float("inf")
    return float(mse[-1]), float(mse[-1] / mse[0])


def main() -> None:
    for variant in VARIANTS:
        scheme = variant.scheme.model_dump()
        candidates = []
        for q1, q2 in itertools.product(Q1, Q2):
            weights = {"q1": q1, "q2": q2, "r": 1.0}
            final, ratio = _final_over_first({"scheme": scheme, "weights": weights})
            lab, robust = _final_over_first({"scheme": scheme, "weights": weights, **LAB_CONDITIONS})
            needed = 1e-3 if scheme["mode"] == "ilc" else 1.0
            ok = ratio < needed and robust < 1.0
            print(
                f"{variant.scheme.key:15s} q1={q1:<7g} q2={q2:<5g} final={final:.3e} "
                f"final/first={ratio:.2e} lab final={lab:.3e} lab final/first={robust:.2e} {'ok' if ok else '-'}",
                flush=True,
            )
            if ok:
                candidates.append((lab, q1, q2))
        if not candidates:
            print(f"{variant.scheme.key}: no grid point meets the rule")
            continue
        best = min(c[0] for c in candidates)
        lab, q1, q2 = min((c for c in candidates if c[0] <= 1.5 * best), key=lambda c: (c[1], c[2]))
        print(f"CHOICE {variant.scheme.key}: q1={q1:g} q2={q2:g} r=1 (lab MSE at trial 200 {lab:.3e})", flush=True)


if __name__ == "__main__":
    main()
