"""What one start of `ilcrc serve` costs: the wall time until /api/health answers, and the CPU of its process
tree (the service, its forkserver and its workers) once the workers have warmed up; beside a baseline measured
in the same run, a Python process that only imports the third-party stack the service is built on.

    .venv/bin/python bench/service_start.py                 # 5 starts and 5 baselines, alternating
    .venv/bin/python bench/service_start.py --repeats 3 --json

The suite starts about 40 services (restarts, outages, settings), and each browser module's worker shares one:
this is the figure that a cheaper start lowers. Printed: the median, min and max of each, the ratios of the
medians (start / baseline), and the load average at start and end. Bytecode is cached as the environment says
(scripts/test.sh unsets PYTHONDONTWRITEBYTECODE; without the cache each start compiles the project again).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import psutil  # the test extra has it (through distributed); tests/dask uses it too

sys.path.insert(0, str(Path(__file__).resolve().parent))
from load import local_service  # bench/load.py, beside this script

BASELINE_IMPORTS = "import numpy, scipy.linalg, fastapi, uvicorn, sqlalchemy, alembic, pydantic, viser"
"""What any service on this stack imports, whatever it does itself."""


def tree_cpu_s(root: int) -> float:
    """User + system CPU of `root` and every descendant alive now, with what their exited children spent."""
    service = psutil.Process(root)
    return sum(
        times.user + times.system + times.children_user + times.children_system
        for times in (process.cpu_times() for process in [service, *service.children(recursive=True)])
    )


def one_start(settle_s: float) -> tuple[float, float]:
    """(seconds until /api/health answered, CPU-s of the service's tree `settle_s` later)."""
    t0 = time.monotonic()
    with local_service(workers=2) as service:
        ready = time.monotonic() - t0
        time.sleep(settle_s)
        return ready, tree_cpu_s(service.pid)


def one_baseline() -> tuple[float, float]:
    """(wall seconds, CPU-s) of a Python that imports BASELINE_IMPORTS and exits."""
    before = os.times()
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-c", BASELINE_IMPORTS], check=True)
    wall = time.monotonic() - t0
    after = os.times()
    return wall, (after.children_user - before.children_user) + (after.children_system - before.children_system)


def _summary(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--settle", type=float, default=4.0, help="seconds after ready before the CPU is read")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()
    load_start = os.getloadavg()
    starts, baselines = [], []
    for _ in range(args.repeats):
        baselines.append(one_baseline())
        starts.append(one_start(args.settle))
    report = {
        "repeats": args.repeats,
        "start_ready_s": _summary([ready for ready, _ in starts]),
        "start_cpu_s": _summary([cpu for _, cpu in starts]),
        "baseline_wall_s": _summary([wall for wall, _ in baselines]),
        "baseline_cpu_s": _summary([cpu for _, cpu in baselines]),
        "loadavg_start": load_start,
        "loadavg_end": os.getloadavg(),
    }
    report["ratio_ready"] = report["start_ready_s"]["median"] / report["baseline_wall_s"]["median"]
    report["ratio_cpu"] = report["start_cpu_s"]["median"] / report["baseline_cpu_s"]["median"]
    if args.json:
        print(json.dumps(report))
        return
    units = {"start_ready_s": "s", "start_cpu_s": "CPU-s", "baseline_wall_s": "s", "baseline_cpu_s": "CPU-s"}
    for name, unit in units.items():
        row = report[name]
        print(f"{name:16s} median {row['median']:.2f} {unit} (min {row['min']:.2f}, max {row['max']:.2f})")
    print(f"start / baseline: ready {report['ratio_ready']:.2f}x, CPU {report['ratio_cpu']:.2f}x")
    start, end = (" ".join(f"{x:.1f}" for x in load) for load in (load_start, report["loadavg_end"]))
    print(f"load average (1, 5, 15 min): start {start}, end {end}")


if __name__ == "__main__":
    main()
