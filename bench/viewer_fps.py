"""Frame rate of the 3D view while the API answers requests, against a real `ilcrc serve`.

    .venv/bin/python -m bench.viewer_fps [--seconds 8] [--tabs 2] [--threads 4]

Starts the service (API and viewer in one process), runs a short ILC run, then measures the API
(requests per second, median and 95th-percentile latency of trial and run-list requests) first
alone and then with `--tabs` viewer tabs playing. A tab's frame rate is the number of belt pose
updates it received per second (the belt moves on every frame, so no update is deduplicated).
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import tempfile
import threading
import time
from pathlib import Path

import httpx

from tests.support.live_server import live_service
from tests.viewer.fake_client import FakeClient

SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 10}


def wait_done(client: httpx.Client, run_id: int) -> None:
    """Poll the run until it is done."""
    while (status := client.get(f"/api/runs/{run_id}").json()["status"]) != "done":
        if status in ("failed", "cancelled"):
            raise RuntimeError(f"run {run_id} ended {status}")
        time.sleep(0.5)


def load_api(url: str, run_id: int, seconds: float, threads: int) -> dict[str, float]:
    """Hammer trial and list requests from `threads` threads; requests/s and latency percentiles (ms)."""
    latencies: list[float] = []
    lock = threading.Lock()
    stop = time.monotonic() + seconds

    def worker(offset: int) -> None:
        with httpx.Client(base_url=url, timeout=30.0) as client:
            for k in itertools.cycle(range(1, SPEC["trials"] + 1)):
                if time.monotonic() >= stop:
                    return
                path = f"/api/runs/{run_id}/trials/{k}" if (k + offset) % 2 else "/api/runs"
                start = time.perf_counter()
                client.get(path).raise_for_status()
                with lock:
                    latencies.append(1e3 * (time.perf_counter() - start))

    pool = [threading.Thread(target=worker, args=(i,)) for i in range(threads)]
    for thread in pool:
        thread.start()
    for thread in pool:
        thread.join()
    ordered = sorted(latencies)
    return {"rps": len(ordered) / seconds, "p50": statistics.median(ordered), "p95": ordered[int(0.95 * len(ordered))]}


def belt_updates(tab: FakeClient) -> int:
    """How many frames the tab has received."""
    return sum(1 for m in tab.messages() if m["type"] == "SetPositionMessage" and m["name"] == "/conveyor/belt")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--tabs", type=int, default=2)
    parser.add_argument("--threads", type=int, default=4)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp, live_service(Path(tmp), workers=1) as svc:
        with httpx.Client(base_url=svc.url, timeout=30.0) as client:
            run_id = client.post("/api/runs", json={"spec": SPEC, "name": "bench"}).json()["id"]
            wait_done(client, run_id)
        alone = load_api(svc.url, run_id, args.seconds, args.threads)
        tabs = [FakeClient(svc.viewer_port, f"/run/{run_id}/trial/{1 + i}") for i in range(args.tabs)]
        time.sleep(2.0)
        before, start = [belt_updates(tab) for tab in tabs], time.monotonic()
        shared = load_api(svc.url, run_id, args.seconds, args.threads)
        elapsed = time.monotonic() - start
        fps = [(belt_updates(tab) - n) / elapsed for tab, n in zip(tabs, before)]
        for tab in tabs:
            tab.close()
    print(f"API alone:             {alone['rps']:7.1f} req/s  p50 {alone['p50']:6.1f} ms  p95 {alone['p95']:6.1f} ms")
    print(f"API with {args.tabs} tab(s):      {shared['rps']:7.1f} req/s  p50 {shared['p50']:6.1f} ms  p95 {shared['p95']:6.1f} ms")
    print("viewer frames per second per tab, during that load: " + ", ".join(f"{f:.1f}" for f in fps))


if __name__ == "__main__":
    main()
