"""Latency of the launch preview (`POST /api/designs/preview`) as a user moving q1 sees it, against the
engine's `preview` of the same specs in this process.

    .venv/bin/python bench/preview_latency.py             # starts its own service (loopback, temp files)
    .venv/bin/python bench/preview_latency.py --url http://127.0.0.1:8000

Rows (medians): the gantry's default run (three axes, 200 trials, N = 200) at --steps values of q1 on a log
grid, each a new design as the slider gives it (new: no remembered Riccati solution for that q1; again: the
same spec asked a second time), and a burst of --burst previews sent at once, which the service's one
preview slot answers with 200 for the first and 429 for the others instead of queueing them.
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import httpx
from load import local_service  # bench/load.py, beside this script

from ilcrc.engine.preview import preview

HEADERS = {"X-Requested-With": "ilcrc"}


def _spec(q1: float) -> dict[str, Any]:
    return {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "weights": {"q1": q1, "q2": 0.01, "r": 1}}


def _post(client: httpx.Client, spec: dict[str, Any]) -> tuple[float, int]:
    t = time.perf_counter()
    status = client.post("/api/designs/preview", json={"spec": spec}).status_code
    return time.perf_counter() - t, status


def _in_process(spec: dict[str, Any]) -> float:
    t = time.perf_counter()
    preview(spec)
    return time.perf_counter() - t


def measure(url: str, steps: int, burst: int) -> None:
    grid = [10 ** (-2 + 4 * k / (steps - 1)) for k in range(steps)]
    with httpx.Client(base_url=url, headers=HEADERS, timeout=120) as client:
        _post(client, _spec(0.5))  # the worker imports the engine once
        new = [_post(client, _spec(q1)) for q1 in grid]
        again = [_post(client, _spec(q1)) for q1 in grid]
        assert {s for _, s in new + again} == {200}, (new, again)
        local_new = [_in_process(_spec(q1 * 1.01)) for q1 in grid]
        local_again = [_in_process(_spec(q1 * 1.01)) for q1 in grid]
        with ThreadPoolExecutor(burst) as pool:
            codes = list(pool.map(lambda q1: _post(client, _spec(q1))[1], [3.3 + k for k in range(burst)]))
    print(f"preview at N = 200, 3 axes, 200 trials ({steps} values of q1), median seconds:")
    for label, remote, local in (("new design", new, local_new), ("same again", again, local_again)):
        service_s = statistics.median(t for t, _ in remote)
        print(f"  {label:12} service {service_s:.3f}   in process {statistics.median(local):.3f}")
    print(f"  burst of {burst} at once: {codes.count(200)} x 200, {codes.count(429)} x 429")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", help="a running service")
    parser.add_argument("--steps", type=int, default=9)
    parser.add_argument("--burst", type=int, default=8)
    args = parser.parse_args()
    if args.url:
        measure(args.url, args.steps, args.burst)
        return
    with local_service() as url:
        measure(url, args.steps, args.burst)


if __name__ == "__main__":
    main()
