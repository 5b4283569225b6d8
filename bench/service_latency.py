"""Time from POST /api/runs to the run's `done` event, for one default run and for ten at once.

    .venv/bin/ilcrc serve --port 8000 &          # any running service
    .venv/bin/python bench/service_latency.py --url http://127.0.0.1:8000

Each run is followed on its SSE stream (one thread per run); "ten at once" is the time from the first
POST until the last of the ten has ended. The default run is the gantry's: three axes, 200 trials.

With --samples N it also times a user's tuning loop at that N (ILC two models, one axis, 200 trials): a
cold run (its observer weight qo1 is nudged by a per-invocation factor of about 1e-6, so no stored
Riccati solution applies), a re-tune with q1 doubled (the estimator's solution is reused from the
service's store) and the same spec again.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from ilcrc.client import Client

DEFAULT_SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}


def _one(url: str, t0: float, spec: dict[str, Any] = DEFAULT_SPEC) -> tuple[float, str]:
    with Client(url) as api:
        run = api.submit(spec, tags=["bench"])
        status = api.wait(run["id"])["status"]
    return time.perf_counter() - t0, status


def _tuning(url: str, n_samples: int) -> None:
    nudge = 1.0 + 1e-6 * (time.time_ns() % 997 + 1)
    cold = {**DEFAULT_SPEC, "samples": n_samples, "axes": {"x": {}}, "observer": {"qo1": nudge}}
    steps = [
        ("cold", cold),
        ("re-tune, q1 0.1 -> 0.2", {**cold, "weights": {"q1": 0.2, "q2": 0.01, "r": 1.0}}),
        ("same spec again", cold),
    ]
    for label, spec in steps:
        elapsed, status = _one(url, time.perf_counter(), spec)
        print(f"N = {n_samples}, {label}: POST -> {status} in {elapsed:.2f} s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", default="http://127.0.0.1:8000")
    parser.add_argument("--many", type=int, default=10)
    parser.add_argument("--samples", type=int, nargs="*", default=[], help="also time a tuning loop at these N")
    args = parser.parse_args()
    with Client(args.url) as api:
        workers = api.schemes()["server_limits"]["workers"]
    elapsed, status = _one(args.url, time.perf_counter())
    print(f"one default run: POST -> {status} in {elapsed:.2f} s ({workers} workers)")
    t0 = time.perf_counter()
    with ThreadPoolExecutor(args.many) as pool:
        results = list(pool.map(lambda _i: _one(args.url, t0), range(args.many)))
    statuses = sorted({s for _t, s in results})
    print(
        f"{args.many} default runs at once: all {statuses} in {max(t for t, _s in results):.2f} s "
        f"(first done after {min(t for t, _s in results):.2f} s)"
    )
    for n_samples in args.samples:
        _tuning(args.url, n_samples)


if __name__ == "__main__":
    main()
