"""CPU the service spends per read request, by endpoint: what 50 concurrent readers queue behind.

    .venv/bin/python bench/read_cost.py              # starts its own service (temp SQLite, --workers 2)
    .venv/bin/python bench/read_cost.py --runs 15 --requests 200

Latency under load (bench/load.py) depends on every other process on the machine; the CPU seconds the
service's process accrues per request (from /proc, user + system, all its threads) do not, so they show
what a change to the read path bought even on a busy machine. Each endpoint is read `--requests` times,
one request after the other, in `--batches` batches; printed: the median over batches of CPU ms per
request, and its ratio to GET /api/health, the cheapest route (the baseline of the same run: the
middleware, the event loop and HTTP alone). Linux only (/proc).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import httpx
from load import cpu_seconds, default_spec, local_service  # bench/load.py, beside this script


def _wait_done(api: httpx.Client, run_ids: list[int]) -> None:
    while any(api.get(f"/runs/{i}").json()["status"] in ("queued", "running") for i in run_ids):
        time.sleep(0.5)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=15, help="done runs in the store (three axes, 50 trials each)")
    parser.add_argument("--requests", type=int, default=100, help="requests per batch")
    parser.add_argument("--batches", type=int, default=5)
    args = parser.parse_args(argv)
    with local_service(workers=2) as service:
        api = httpx.Client(base_url=f"{service.url}/api", headers={"X-Requested-With": "ilcrc"}, timeout=60)
        run_ids = [api.post("/runs", json={"spec": default_spec(i, 50)}).json()["id"] for i in range(args.runs)]
        _wait_done(api, run_ids)
        first = run_ids[0]
        endpoints = [
            "/health",
            "/schemes",
            "/runs",
            f"/runs/{first}",
            f"/runs/{first}/metrics",
            f"/runs/{first}/trials/1",
        ]
        print(f"CPU of the service per request ({args.runs} done runs; median of {args.batches} x {args.requests})")
        print(f"{'endpoint':32s} {'CPU ms':>8s} {'x health':>9s}")
        floor = None
        for endpoint in endpoints:
            api.get(endpoint).raise_for_status()  # the first read of a run may encode and keep its body
            per_request = []
            for _ in range(args.batches):
                before = cpu_seconds(service.pid)
                for _ in range(args.requests):
                    api.get(endpoint).raise_for_status()
                per_request.append((cpu_seconds(service.pid) - before) / args.requests)
            cost = statistics.median(per_request)
            floor = floor or cost
            print(f"GET /api{endpoint:28s} {1e3 * cost:8.2f} {cost / floor:9.1f}")
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
