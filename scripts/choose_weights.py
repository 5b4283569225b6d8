"""Choose the default LQR weights of the seven variants from their sweeps on a running service.

The sweeps are `examples/sweeps/choose_weights/<variant>.json`: q1 in {0.1, 1, 10, 100, 1000} x q2 in
{0.01, 1}, r = 1, on the three-axis gantry for 200 trials, each point on the nominal plant (condition 0)
and in "lab conditions" (condition 1: `LAB_CONDITIONS`, a true plant with 30 % more gain than the design
model and 10 um measurement noise). The service runs them; this script applies the rule of
docs/weights.md to the points: a point is admissible when its nominal run learns (MSE at the last trial
below 1e-3 x trial 1 for ILC, below trial 1 for RC) and its lab run does not diverge (last trial below
trial 1). Among those, the lowest lab MSE at the last trial wins; within a factor 1.5 of it, the smallest
q1 (then q2). A sweep's own `best` is the lowest worst-case MSE without that tie rule.

    .venv/bin/ilcrc serve &                       # or any service: --url, else ILCRC_URL
    .venv/bin/python scripts/choose_weights.py     # a line per point, then the choice per variant
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from ilcrc.client import Client
from ilcrc.commands import DEFAULT_URL

SWEEPS = Path(__file__).resolve().parents[1] / "examples" / "sweeps" / "choose_weights"
TIE = 1.5


def admissible(point: dict[str, Any], mode: str) -> bool:
    """The rule's test of one point: the nominal run learns, the lab run does not diverge."""
    nominal, lab = point["runs"]
    if nominal["status"] != "done" or lab["status"] != "done":
        return False
    needed = 1e-3 if mode == "ilc" else 1.0
    return nominal["final_mse"] < needed * nominal["first_mse"] and lab["final_mse"] < lab["first_mse"]


def choose(points: list[dict[str, Any]], mode: str) -> dict[str, Any] | None:
    """The admissible point of lowest lab MSE, or within `TIE` of it the one of smallest (q1, q2)."""
    candidates = [p for p in points if admissible(p, mode)]
    if not candidates:
        return None
    best = min(p["runs"][1]["final_mse"] for p in candidates)
    near = [p for p in candidates if p["runs"][1]["final_mse"] <= TIE * best]
    return min(near, key=lambda p: (p["params"]["weights.q1"], p["params"]["weights.q2"]))


def _mse(run: dict[str, Any]) -> str:
    return f"{run['final_mse']:.3e}" if run["final_mse"] is not None else run["status"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default=os.environ.get("ILCRC_URL") or DEFAULT_URL)
    args = parser.parse_args()
    with Client(args.url) as api:
        for path in sorted(SWEEPS.glob("*.json")):
            body = json.loads(path.read_text())
            mode = body["spec"]["scheme"]["mode"]
            sweep = api.wait_sweep(api.submit_sweep(body)["id"])
            for p in sweep["points"]:
                nominal, lab = p["runs"]
                ok = "ok" if admissible(p, mode) else "-"
                print(
                    f"{path.stem:15s} q1={p['params']['weights.q1']:<7g} q2={p['params']['weights.q2']:<5g} "
                    f"final={_mse(nominal)} lab final={_mse(lab)} {ok}",
                    flush=True,
                )
            chosen = choose(sweep["points"], mode)
            if chosen is None:
                print(f"{path.stem}: no grid point meets the rule (sweep {sweep['id']})")
                continue
            q1, q2, lab = chosen["params"]["weights.q1"], chosen["params"]["weights.q2"], chosen["runs"][1]["final_mse"]
            print(
                f"CHOICE {path.stem}: q1={q1:g} q2={q2:g} r=1 "
                f"(lab MSE at the last trial {lab:.3e}; sweep {sweep['id']})",
                flush=True,
            )


if __name__ == "__main__":
    main()
