"""Points per second of a weight sweep through a real `ilcrc serve`: on the local process pool and on a
Dask LocalCluster (ILCRC_DASK_SCHEDULER), in one run.

    .venv/bin/python bench/sweep.py                  # 100 points, 2 workers each, three-axis ILC runs
    .venv/bin/python bench/sweep.py --points 20 --json

A point is a normal run (POST /api/runs, the gantry's three axes, `--trials` trials) with its own q1,
log-spaced over `--q1` (so no two designs are alike and none is remembered); the same points go to both
services. Each service is started, warmed with two runs, then timed from the first submission to the last
point stored (polling GET /api/runs by the sweep's tag every `POLL_S`). Printed per executor: points per
second, and where a point's time went, as medians over the points: waiting in the queue (created ->
started), on a worker until stored (started -> finished), and, in this process, a point's design, its
trials and the making of its `Outcome` (metrics and compressed signals), as a warm worker pays them. Then
the ratio of the two rates, whether every point's final MSE is the same to the bit on both, and the load average (the
machine may be shared).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from dataclasses import asdict, dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import httpx
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from load import local_service  # bench/load.py, beside this script

_SCHEME = {"mode": "ilc", "models": 2, "error_path": "current"}
_ENDED = ("done", "failed", "cancelled")
POLL_S = 0.25
"""Between two looks at the sweep's progress: three list requests each, which cost the service CPU that the
workers share (every 50 ms was 60 requests a second); a sweep's end is seen at most this late."""


@dataclass
class SweepFigures:
    """One executor's sweep."""

    executor: str
    points: int
    done: int
    seconds: float
    points_per_s: float
    queued_s_median: float
    on_worker_s_median: float


def sweep_specs(points: int, trials: int, q1: tuple[float, float]) -> list[dict[str, Any]]:
    """The sweep's points: q1 log-spaced over `q1`, q2 and r at their defaults."""
    return [
        {"scheme": _SCHEME, "trials": trials, "weights": {"q1": float(value), "q2": 0.01, "r": 1.0}}
        for value in np.geomspace(q1[0], q1[1], points)
    ]


def _wait(client: httpx.Client, tag: str, total: int, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        ended = sum(
            client.get("/api/runs", params={"tag": tag, "status": status, "limit": 1}).json()["count"]
            for status in _ENDED
        )
        if ended >= total:
            return
        if time.monotonic() > deadline:
            raise RuntimeError(f"{total - ended} of {total} points still open after {timeout_s} s")
        time.sleep(POLL_S)


def _seconds(run: dict[str, Any], start: str, end: str) -> float:
    return (datetime.fromisoformat(run[end]) - datetime.fromisoformat(run[start])).total_seconds()


def time_sweep(
    url: str, executor: str, specs: list[dict[str, Any]], timeout_s: float
) -> tuple[SweepFigures, list[float | None]]:
    """Warm the service, submit every point, wait for all; the figures and each point's final MSE."""
    with httpx.Client(base_url=url, timeout=60) as client:
        warm = [client.post("/api/runs", json={"spec": spec, "tags": ["warm"]}).json()["id"] for spec in specs[:2]]
        _wait(client, "warm", len(warm), timeout_s)
        tag = f"sweep-{executor}"
        t0 = time.perf_counter()
        ids = [client.post("/api/runs", json={"spec": spec, "tags": [tag]}).json()["id"] for spec in specs]
        _wait(client, tag, len(ids), timeout_s)
        seconds = time.perf_counter() - t0
        runs = [client.get(f"/api/runs/{run_id}").json() for run_id in ids]
    done = [run for run in runs if run["status"] == "done"]
    figures = SweepFigures(
        executor=executor,
        points=len(ids),
        done=len(done),
        seconds=seconds,
        points_per_s=len(ids) / seconds,
        queued_s_median=statistics.median(_seconds(run, "created_at", "started_at") for run in done),
        on_worker_s_median=statistics.median(_seconds(run, "started_at", "finished_at") for run in done),
    )
    return figures, [run["summary"]["final_mse"] if run["summary"] else None for run in runs]


def point_costs(specs: list[dict[str, Any]], repeats: int = 5) -> dict[str, float]:
    """Median seconds, in this process, of what a worker pays for a point: its design (`design_axes`: the
    state-feedback Riccati equation of its own q1, solved cold; the estimator's, which q1 does not touch,
    remembered from the first point, as in a warm worker), its trials (`ilcrc.engine.run` once the design
    is remembered) and `outcome_of` (metrics and compressed signals for the store)."""
    from ilcrc.engine import design_axes, run, solutions
    from ilcrc.service.outcome import outcome_of

    solutions.use_directory(None)
    run(specs[-1])
    design, trials, outcome = [], [], []
    for spec in specs[:repeats]:
        t0 = time.perf_counter()
        design_axes(spec)
        t1 = time.perf_counter()
        result = run(spec)
        t2 = time.perf_counter()
        outcome_of(result)
        design.append(t1 - t0)
        trials.append(t2 - t1)
        outcome.append(time.perf_counter() - t2)
    return {
        "design_s": statistics.median(design),
        "trials_s": statistics.median(trials),
        "outcome_s": statistics.median(outcome),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=100)
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2, help="local pool processes = LocalCluster workers")
    parser.add_argument("--q1", type=float, nargs=2, default=[1e-3, 1.0], metavar=("LOW", "HIGH"))
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per sweep before giving up")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")
    args = parser.parse_args()
    from distributed import LocalCluster

    specs = sweep_specs(args.points, args.trials, (args.q1[0], args.q1[1]))
    load_before = os.getloadavg()
    with local_service(workers=args.workers) as service:
        local, local_mse = time_sweep(service.url, "local", specs, args.timeout)
    with (
        LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        local_service(settings={"ILCRC_DASK_SCHEDULER": cluster.scheduler_address}) as service,
    ):
        dask, dask_mse = time_sweep(service.url, "dask", specs, args.timeout)
    report = {
        "sweeps": [asdict(local), asdict(dask)],
        "ratio_dask_to_local": dask.points_per_s / local.points_per_s,
        "same_final_mse": local_mse == dask_mse,
        "point_costs_median": point_costs(specs),
        "trials": args.trials,
        "load_average": {"start": load_before, "end": os.getloadavg()},
    }
    if args.json:
        print(json.dumps(report))
        return
    for figures in (local, dask):
        print(
            f"{figures.executor:>5}: {figures.points_per_s:5.2f} points/s ({figures.done}/{figures.points} done in "
            f"{figures.seconds:.1f} s); median per point: queued {figures.queued_s_median:.2f} s, "
            f"on a worker until stored {figures.on_worker_s_median:.3f} s"
        )
    print(f"dask / local: {report['ratio_dask_to_local']:.2f}; same final MSE to the bit: {report['same_final_mse']}")
    costs = report["point_costs_median"]
    print(
        f"a point in this process: design {costs['design_s']:.3f} s, {args.trials} trials {costs['trials_s']:.3f} s, "
        f"outcome for the store {costs['outcome_s']:.3f} s"
    )
    print(
        "load average (1, 5, 15 min): start {:.1f} {:.1f} {:.1f}, end {:.1f} {:.1f} {:.1f}".format(
            *load_before, *report["load_average"]["end"]
        )
    )


if __name__ == "__main__":
    main()
