"""A single run's time from POST /api/runs to `done` while a 200-point sweep runs, against the same run on the
idle service, in one invocation (issue 25: 0.45 s idle, 12.86 s behind a sweep when the pool's queue was first
in, first out); and whether seven sweeps of 100 points leave a plain POST /api/runs its room (no 429).

    .venv/bin/python bench/fair_share.py                 # 2 workers, 5 single runs each way, a 200-point sweep
    .venv/bin/python bench/fair_share.py --repeats 9 --points 300

The single run is the gantry's default (three axes, 200 trials), warmed first; the sweep's points are the same
spec with q1 log-spaced over 0.1..1000 (no two designs alike). Idle and busy runs are posted one after
another, each followed on its own stream; the busy ones only while the sweep still has points queued. Printed:
the medians, their ratio against the target of 3, how far the sweep got meanwhile, and the load average
(the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from datetime import datetime
from typing import Any

import httpx
from load import local_service  # bench/load.py, beside this script

from ilcrc.client import Client

SPEC: dict[str, Any] = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}
TARGET = 3.0
"""A single run during a sweep is done within this many times its idle time (issue 25)."""


def _single(api: Client) -> tuple[float, float, float]:
    """Seconds from POST to the run's `done` event, and of those, queued (created -> started) and on a worker
    until stored (started -> finished), as the service recorded them."""
    t0 = time.perf_counter()
    created = api.submit(SPEC, tags=["bench"])
    status = api.wait(created["id"])["status"]
    elapsed = time.perf_counter() - t0
    if status != "done":
        raise RuntimeError(f"run {created['id']} ended {status}")
    run = api.run(created["id"])
    created_at, started, finished = (
        datetime.fromisoformat(run[k]) for k in ("created_at", "started_at", "finished_at")
    )
    return elapsed, (started - created_at).total_seconds(), (finished - started).total_seconds()


def _sweep(points: int, name: str) -> dict[str, Any]:
    return {"spec": SPEC, "grid": {"weights.q1": {"log": [0.1, 1000], "points": points}}, "name": name}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--points", type=int, default=200)
    args = parser.parse_args()
    with local_service(workers=args.workers) as service, Client(service.url) as api:
        for _ in range(2):
            _single(api)  # warm: the workers' first runs and the design in their memory
        idle = [_single(api) for _ in range(args.repeats)]
        sweep = api.submit_sweep(_sweep(args.points, "bench sweep"))
        time.sleep(2.0)  # the sweep's runs fill the workers first
        busy = []
        for _ in range(args.repeats):
            progress = api.sweep(sweep["id"])["progress"]
            if progress["done"] >= progress["total"] - 2 * args.workers:
                print("the sweep ended before the busy runs did: give more --points", flush=True)
                break
            busy.append(_single(api))
        reached = api.sweep(sweep["id"])["progress"]
        api.cancel_sweep(sweep["id"])
        many = [api.submit_sweep(_sweep(100, f"bench sweep {k}"))["id"] for k in range(7)]
        time.sleep(1.0)
        created = httpx.post(f"{service.url}/api/runs", json={"spec": SPEC}, headers={"X-Requested-With": "ilcrc"})
        for sweep_id in many:
            api.cancel_sweep(sweep_id)
    idle_s, busy_s = statistics.median(t[0] for t in idle), statistics.median(t[0] for t in busy)
    ratio = busy_s / idle_s
    print(f"workers {args.workers}, single run: gantry default (3 axes, 200 trials), {args.repeats} repeats")
    for label, times in (("idle", idle), (f"during a {args.points}-point sweep", busy)):
        print(
            f"{label + ':':34} POST -> done median {statistics.median(t[0] for t in times):.2f} s"
            f" (queued {statistics.median(t[1] for t in times):.2f} s, on a worker"
            f" {statistics.median(t[2] for t in times):.2f} s; all: {_list([t[0] for t in times])})"
        )
    print(f"ratio busy / idle: {ratio:.2f}  (target <= {TARGET:g}: {'met' if ratio <= TARGET else 'NOT met'})")
    print(f"the sweep meanwhile: {reached['done']} of {reached['total']} points done")
    print(f"seven sweeps of 100 points, then POST /api/runs: {created.status_code}")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def _list(values: list[float]) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


if __name__ == "__main__":
    main()
