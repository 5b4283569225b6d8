"""Time from POST /api/runs to the run's `done` event, against the same specs run in this process.

    .venv/bin/python bench/service_latency.py                # starts its own services (loopback, temp files)
    .venv/bin/python bench/service_latency.py --url http://127.0.0.1:8000   # warm rows only, any service

Rows (medians of --repeats; every row is measured in this invocation, so that a noisy machine moves
both sides alike):

- one default run (the gantry's: three axes, 200 trials), warm: the same spec again on a service that
  has run it, against `engine.run` in this process with its Riccati solutions in memory;
  then where its time goes: the POST's answer, and the run's own timestamps (queued -> started -> finished)
  against the client's `done`;
- the same, cold: the first run of a service just started on an empty database and solution store,
  against `engine.run` in this process after `solutions.forget()` with no store on disk;
- the paper set (the seven variants of `ilcrc reproduce`, 200 trials) posted at once to a service with
  2 workers, until the last is done, warm and cold, against the seven run one after another here;
- the design analysis at each N of --analysis-samples (default 200; one repeat above N = 400) of a
  default spec with 2 trials: `POST /api/designs`, and `GET /api/runs/{id}/analysis` of a run of it,
  the first call (computed) and the next ones (stored);
- with --samples N, a user's tuning loop at that N (ILC two models, one axis): a cold run, a re-tune
  with q1 doubled (the estimator's solution is reused), the same spec again.

Each run is followed on its SSE stream. The service and this process both use one BLAS thread.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime
from typing import Any

import httpx
from load import local_service  # bench/load.py, beside this script

from ilcrc.client import Client
from ilcrc.engine import VARIANTS, run, solutions

DEFAULT_SPEC: dict[str, Any] = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}}
PAPER_SET: list[dict[str, Any]] = [{"scheme": v.scheme.model_dump(), "trials": 200} for v in VARIANTS]


def _through_service(url: str, specs: list[dict[str, Any]]) -> tuple[float, list[int]]:
    """Seconds from the first POST until the last run is done (each followed on its own stream), and the ids.

    The clients (an HTTP connection pool and an SSL context each: about 10 ms) are made before the clock starts.
    """
    clients = [Client(url) for _ in specs]

    def one(job: tuple[Client, dict[str, Any]]) -> int:
        api, spec = job
        created = api.submit(spec, tags=["bench"])
        status = api.wait(created["id"])["status"]
        if status != "done":
            raise RuntimeError(f"run {created['id']} ended {status}")
        return int(created["id"])

    with ThreadPoolExecutor(len(specs)) as pool:
        t0 = time.perf_counter()
        ids = list(pool.map(one, zip(clients, specs, strict=True)))
        elapsed = time.perf_counter() - t0
    for api in clients:
        api.close()
    return elapsed, ids


def _in_process(specs: list[dict[str, Any]], *, cold: bool) -> float:
    if cold:
        solutions.forget()
    t0 = time.perf_counter()
    for spec in specs:
        run(spec)
    return time.perf_counter() - t0


def _median(measure: Callable[[], float], repeats: int) -> float:
    return statistics.median(measure() for _ in range(repeats))


def _row(label: str, service_s: float, process_s: float) -> None:
    print(
        f"{label}: service {service_s:.3f} s, in process {process_s:.3f} s ({service_s / process_s:.2f}x)", flush=True
    )


def _cold(specs: list[dict[str, Any]], workers: int, repeats: int) -> float:
    """Median over `repeats` fresh services of the first submission of `specs`."""
    times = []
    for _ in range(repeats):
        with local_service(workers=workers, ready_timeout_s=120) as service:
            times.append(_through_service(service.url, specs)[0])
    return statistics.median(times)


def _analysis(url: str, n_samples: int, repeats: int) -> None:
    """POST /api/designs of a default spec at N, and GET /api/runs/{id}/analysis of a run of it: the first
    call (computed) and the next ones (stored)."""
    spec = {**DEFAULT_SPEC, "samples": n_samples, "trials": 2}
    _, (run_id,) = _through_service(url, [spec])
    with httpx.Client(base_url=f"{url}/api", timeout=900) as api:

        def timed(method: str, path: str, **kwargs: Any) -> float:
            t = time.perf_counter()
            api.request(method, path, **kwargs).raise_for_status()
            return time.perf_counter() - t

        design_s = _median(lambda: timed("POST", "/designs", json={"spec": spec}), repeats)
        text = f"analysis at N = {n_samples}: POST /api/designs {design_s:.3f} s"
        if "/api/runs/{run_id}/analysis" in httpx.get(f"{url}/openapi.json").json()["paths"]:
            first_s = timed("GET", f"/runs/{run_id}/analysis")
            next_s = _median(lambda: timed("GET", f"/runs/{run_id}/analysis"), repeats)
            text += f"; GET /api/runs/{{id}}/analysis first {first_s:.3f} s, next {next_s:.3f} s"
        else:
            text += "; GET /api/runs/{id}/analysis not served here"
        print(text, flush=True)


def _tuning(url: str, n_samples: int) -> None:
    nudge = 1.0 + 1e-6 * (time.time_ns() % 997 + 1)
    cold = {**DEFAULT_SPEC, "samples": n_samples, "axes": {"x": {}}, "observer": {"qo1": nudge}}
    steps = [
        ("cold", cold),
        ("re-tune, q1 0.1 -> 0.2", {**cold, "weights": {"q1": 0.2, "q2": 0.01, "r": 1.0}}),
        ("same spec again", cold),
    ]
    for label, spec in steps:
        elapsed, _ids = _through_service(url, [spec])
        print(f"N = {n_samples}, {label}: POST -> done in {elapsed:.2f} s", flush=True)


def _stages(url: str) -> dict[str, float]:
    """One default run's path, from the client's clock and the run's own timestamps (the service's clock, the
    same machine's): the POST's answer, created -> started (the job reaching a worker and its start recorded),
    started -> finished (the run in the worker, its outcome through the pipe and the store's write), finished
    -> the client's `done` (the event and its stream)."""
    with Client(url) as api:
        t0 = time.time()
        created = api.submit(DEFAULT_SPEC, tags=["bench"])
        posted = time.time()
        api.wait(created["id"])
        done = time.time()
        stored = api.run(created["id"])
    created_at, started_at, finished_at = (
        datetime.fromisoformat(stored[key]).timestamp() for key in ("created_at", "started_at", "finished_at")
    )
    return {
        "POST answered": posted - t0,
        "created -> started": started_at - created_at,
        "started -> finished": finished_at - started_at,
        "finished -> done at the client": done - finished_at,
    }


def _warm_rows(url: str, repeats: int, analysis_samples: list[int]) -> None:
    workers = Client(url).schemes()["server_limits"]["workers"]
    _through_service(url, [DEFAULT_SPEC])
    _in_process([DEFAULT_SPEC], cold=False)
    one = _median(lambda: _through_service(url, [DEFAULT_SPEC])[0], repeats)
    _row(
        f"one default run, warm ({workers} workers)",
        one,
        _median(lambda: _in_process([DEFAULT_SPEC], cold=False), repeats),
    )
    stages = [_stages(url) for _ in range(repeats)]
    parts = ", ".join(f"{key} {statistics.median(s[key] for s in stages):.3f} s" for key in stages[0])
    print(f"  where its time goes (medians of {repeats}): {parts}", flush=True)
    _through_service(url, PAPER_SET)
    paper = _median(lambda: _through_service(url, PAPER_SET)[0], repeats)
    _row(f"paper set, warm ({workers} workers)", paper, _median(lambda: _in_process(PAPER_SET, cold=False), repeats))
    for n_samples in analysis_samples:
        _analysis(url, n_samples, repeats if n_samples <= 400 else 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", help="a running service: warm rows only")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cold-repeats", type=int, default=3, help="fresh services per cold row")
    parser.add_argument("--samples", type=int, nargs="*", default=[], help="also time a tuning loop at these N")
    parser.add_argument("--analysis-samples", type=int, nargs="*", default=[200], help="time the analysis at these N")
    args = parser.parse_args()
    print("load average (1, 5, 15 min) at the start: {:.1f} {:.1f} {:.1f}".format(*os.getloadavg()), flush=True)
    solutions.use_directory(None)  # this process's side: memory only, as a cold design needs
    if args.url:
        _warm_rows(args.url, args.repeats, args.analysis_samples)
        for n_samples in args.samples:
            _tuning(args.url, n_samples)
    else:
        _own_services(args)
    print("load average (1, 5, 15 min) at the end: {:.1f} {:.1f} {:.1f}".format(*os.getloadavg()), flush=True)


def _own_services(args: argparse.Namespace) -> None:
    """Every row, on services this script starts: a warm one, then fresh ones for the cold rows."""
    with local_service(workers=2, ready_timeout_s=120) as service:
        _warm_rows(service.url, args.repeats, args.analysis_samples)
        for n_samples in args.samples:
            _tuning(service.url, n_samples)
    cold_one = _cold([DEFAULT_SPEC], 2, args.cold_repeats)
    _row(
        "one default run, cold (2 workers)",
        cold_one,
        _median(lambda: _in_process([DEFAULT_SPEC], cold=True), args.repeats),
    )
    cold_paper = _cold(PAPER_SET, 2, args.cold_repeats)
    _row("paper set, cold (2 workers)", cold_paper, _median(lambda: _in_process(PAPER_SET, cold=True), args.repeats))


if __name__ == "__main__":
    main()
