"""Time from POST /api/runs to the run's `done` event, for one default run and for ten at once.

    .venv/bin/ilcrc serve --port 8000 &          # any running service
    .venv/bin/python bench/service_latency.py --url http://127.0.0.1:8000

Each run is followed on its SSE stream (one thread per run); "ten at once" is the time from the first
POST until the last of the ten has ended. The default run is the gantry's: three axes, 200 trials.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

from ilcrc.client import Client

DEFAULT_SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}


def _one(url: str, t0: float) -> tuple[float, str]:
    with Client(url) as api:
        run = api.submit(DEFAULT_SPEC, tags=["bench"])
        status = api.wait(run["id"])["status"]
    return time.perf_counter() - t0, status


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--many", type=int, default=10)
    args = parser.parse_args()
    with Client(args.url) as api:
        workers = api.schemes()["server_limits"]["workers"]
    elapsed, status = _one(args.url, time.perf_counter())
    print(f"one default run: POST -> {status} in {elapsed:.2f} s ({workers} workers)")
    t0 = time.perf_counter()
    with ThreadPoolExecutor(args.many) as pool:
        results = list(pool.map(lambda _i: _one(args.url, t0), range(args.many)))
    statuses = sorted({s for _t, s in results})
    print(f"{args.many} default runs at once: all {statuses} in {max(t for t, _s in results):.2f} s "
          f"(first done after {min(t for t, _s in results):.2f} s)")  # fmt: skip


if __name__ == "__main__":
    main()
