"""Frame rate of the 3D view while the API answers requests, against a real `ilcrc serve`.

    .venv/bin/python -m bench.viewer_fps [--seconds 8] [--tabs 2] [--threads 4]

Starts the service (API and viewer in one process), runs a short ILC run, then measures the API
(requests per second, median and 95th-percentile latency of trial and run-list requests, and the
service process's CPU use) first alone and then with `--tabs` viewer tabs playing. A tab's frame
rate is the number of belt pose updates it received per second (the belt moves on every frame, so
no update is deduplicated). The fake tabs and the load run in this process, on the same cores.
"""

from __future__ import annotations

import argparse
import itertools
import os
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


def cpu_seconds(pid: int) -> float:
    """User plus system CPU time of process pid so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def load_api(url: str, run_id: int, seconds: float, threads: int, pid: int) -> dict[str, float]:
    """Hammer trial and list requests from `threads` threads; requests/s, latency (ms), server CPU (%)."""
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
    cpu = cpu_seconds(pid)
    for thread in pool:
        thread.start()
    for thread in pool:
        thread.join()
    ordered = sorted(latencies)
    return {"rps": len(ordered) / seconds, "p50": statistics.median(ordered), "p95": ordered[int(0.95 * len(ordered))],
            "cpu": 100 * (cpu_seconds(pid) - cpu) / seconds}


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
        pid = svc.proc.pid
        idle = cpu_seconds(pid)
        time.sleep(2.0)
        idle = 100 * (cpu_seconds(pid) - idle) / 2.0
        alone = load_api(svc.url, run_id, args.seconds, args.threads, pid)
        tabs = [FakeClient(svc.viewer_port, f"/run/{run_id}/trial/{1 + i}") for i in range(args.tabs)]
        time.sleep(2.0)
        playing = cpu_seconds(pid)
        time.sleep(2.0)
        playing = 100 * (cpu_seconds(pid) - playing) / 2.0
        before, start = [belt_updates(tab) for tab in tabs], time.monotonic()
        shared = load_api(svc.url, run_id, args.seconds, args.threads, pid)
        elapsed = time.monotonic() - start
        fps = [(belt_updates(tab) - n) / elapsed for tab, n in zip(tabs, before)]
        for tab in tabs:
            tab.close()
    print(f"service CPU, idle: {idle:.1f} %; with {args.tabs} tab(s) playing and no requests: {playing:.1f} %")
    for label, row in (("API alone", alone), (f"API with {args.tabs} tab(s)", shared)):
        print(f"{label:<18} {row['rps']:7.1f} req/s  p50 {row['p50']:6.1f} ms  p95 {row['p95']:6.1f} ms"
              f"  service CPU {row['cpu']:5.1f} %")
    print("viewer frames per second per tab, during that load: " + ", ".join(f"{f:.1f}" for f in fps))


if __name__ == "__main__":
    main()
