"""A single run's time from POST /api/runs to `done` while a 200-point sweep runs, against the same run on the
idle service, in one invocation (issue 25: 0.45 s idle, 12.86 s behind a sweep when the pool's queue was first
in, first out); and whether seven sweeps of 100 points leave a plain POST /api/runs its room (no 429).

    .venv/bin/python bench/fair_share.py                 # 2 workers, 7 pairs of single runs, 200-point sweeps
    .venv/bin/python bench/fair_share.py --repeats 11

The single run is the gantry's default (three axes, 200 trials), warmed first; the sweep's points are the same
spec with q1 log-spaced over 0.1..1000 (no two designs alike). Each pair is an idle run, then a run posted once
a new sweep's runs hold every worker (the sweep is cancelled after it), each followed on its own stream, so
that the machine's load drifts on both alike. Printed: the medians (with the time queued and on a worker, as
the service recorded them), their ratio and the median of the pairs' ratios against the target of 3, a sweep's
rate alone (what sharing may cost it), and the load average (the machine may be shared).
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


def _until(check: Any, timeout_s: float = 300.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not check():
        if time.monotonic() > deadline:
            raise RuntimeError("timed out")
        time.sleep(0.05)


def _running(api: Client, tag: str | None = None) -> int:
    return int(api.runs(status="running", tag=tag, limit=1)["count"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--alone", type=int, default=40, help="points of a sweep timed alone, from submit to done")
    args = parser.parse_args()
    idle, busy = [], []
    with local_service(workers=args.workers, ready_timeout_s=300) as service, Client(service.url) as api:
        for _ in range(2):
            _single(api)  # warm: the workers' first runs and the design in their memory
        for k in range(args.repeats):  # idle and busy in turn, so that the machine's load drifts on both alike
            idle.append(_single(api))
            sweep = api.submit_sweep(_sweep(args.points, f"bench sweep {k}"))
            _until(lambda s=sweep: _running(api, f"sweep-{s['id']}") == args.workers)  # it holds every worker
            busy.append(_single(api))
            api.cancel_sweep(sweep["id"])
            _until(lambda: _running(api) == 0)
            time.sleep(1.0)  # a cancelled run's worker stops at its next trial: let it be idle again
        t0 = time.perf_counter()
        alone = api.wait_sweep(api.submit_sweep(_sweep(args.alone, "bench sweep alone"))["id"], poll_s=0.25)
        rate = alone["progress"]["done"] / (time.perf_counter() - t0)
        many = [api.submit_sweep(_sweep(100, f"bench sweep x{k}"))["id"] for k in range(7)]
        _until(lambda: _running(api) == args.workers)
        created = httpx.post(f"{service.url}/api/runs", json={"spec": SPEC}, headers={"X-Requested-With": "ilcrc"})
        for sweep_id in many:
            api.cancel_sweep(sweep_id)
    idle_s, busy_s = statistics.median(t[0] for t in idle), statistics.median(t[0] for t in busy)
    pairs = statistics.median(b[0] / i[0] for i, b in zip(idle, busy, strict=True))
    print(f"workers {args.workers}, single run: gantry default (3 axes, 200 trials), {args.repeats} pairs")
    for label, times in (("idle", idle), (f"a {args.points}-point sweep on every worker", busy)):
        print(
            f"{label + ':':42} POST -> done median {statistics.median(t[0] for t in times):.2f} s"
            f" (queued {statistics.median(t[1] for t in times):.2f} s, on a worker"
            f" {statistics.median(t[2] for t in times):.2f} s; all: {_list([t[0] for t in times])})"
        )
    verdict = "met" if busy_s / idle_s <= TARGET else "NOT met"
    print(f"ratio of the medians {busy_s / idle_s:.2f}, median of the pairs' ratios {pairs:.2f}")
    print(f"target: busy <= {TARGET:g} x idle: {verdict}")
    print(f"a {args.alone}-point sweep alone, submitted to done: {rate:.2f} points/s")
    print(f"seven sweeps of 100 points, then POST /api/runs: {created.status_code}")
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def _list(values: list[float]) -> str:
    return ", ".join(f"{v:.2f}" for v in values)


if __name__ == "__main__":
    main()
