"""Time a three-axis 200-trial run of the gantry with every rig effect on (issue 18), against the same run
without effects (the delay-line path): median of --repeats runs, wall time in total and of the simulation
alone, and the process's CPU time (what the run costs whatever else the machine runs)."""

from __future__ import annotations

import argparse
import statistics
import time

from ilcrc.engine import run
from ilcrc.engine.rig.effects import EFFECTS


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--trials", type=int, default=200)
    args = parser.parse_args()
    every = {name: {} for name in EFFECTS}
    for key in ("ilc-2-current", "rc-2-previous"):
        mode, models, path = key.split("-")
        base = {"scheme": {"mode": mode, "models": int(models), "error_path": path}, "trials": args.trials}
        run({**base, "trials": 2, "rig": every})  # the compiled kernel loaded (or compiled, once) outside the timing
        for label, spec in (("no effect", base), ("every effect", {**base, "rig": every})):
            totals, sims, cpus = [], [], []
            for _ in range(args.repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                result = run(spec)
                totals.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
                sims.append(result.timings["simulate_s"])
            print(
                f"{key:14s} {label:13s} total {statistics.median(totals):.3f} s, "
                f"simulation {statistics.median(sims):.3f} s, CPU {statistics.median(cpus):.3f} s "
                f"(medians of {args.repeats})"
            )


if __name__ == "__main__":
    main()
