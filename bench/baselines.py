"""The baseline set in process: each classical family (`engine.baselines`) on the three-axis gantry, 200 trials,
design and simulation together; median of --repeats timings of the whole set, wall clock and this process's CPU
time (the latter less sensitive to other load on the machine).

    PYTHONPATH=backend .venv/bin/python bench/baselines.py [--repeats 5] [--trials 200]
"""

from __future__ import annotations

import argparse
import statistics
import time

from ilcrc.engine import run
from ilcrc.engine.baselines import registered

FAMILIES = [family.name for family in registered()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--trials", type=int, default=200)
    args = parser.parse_args()
    run({"scheme": {"family": "p-type"}, "trials": 2})  # imports and first-call costs outside the timing
    per_family: dict[str, list[float]] = {family: [] for family in FAMILIES}
    totals, cpu = [], []
    for _ in range(args.repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        for family in FAMILIES:
            t0 = time.perf_counter()
            run({"scheme": {"family": family}, "trials": args.trials})
            per_family[family].append(time.perf_counter() - t0)
        totals.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    for family, times in per_family.items():
        print(f"{family:<13} median {statistics.median(times) * 1e3:7.1f} ms (3 axes, {args.trials} trials)")
    print(
        f"{'whole set':<13} median {statistics.median(totals):7.3f} s wall, {statistics.median(cpu):.3f} s CPU, "
        f"over {args.repeats} repeats"
    )


if __name__ == "__main__":
    main()
