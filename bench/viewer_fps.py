"""Frame rate of the 3D view while the API answers requests, against a real `ilcrc serve`.

    .venv/bin/python -m bench.viewer_fps [--seconds 8] [--tabs 2] [--threads 4]

Starts the service (API and viewer in one process, on free loopback ports, with a fresh SQLite file), runs a
short ILC run, then measures the API (requests per second, median and 95th-percentile latency of trial and
run-list requests, and the service process's CPU use) first alone and then with `--tabs` viewer tabs
playing. A tab's frame rate is the number of belt pose updates it received per second (the belt moves on
every frame, so no update is deduplicated). The tabs and the load run in this process, on the same cores.
"""

from __future__ import annotations

import argparse
import asyncio
import itertools
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx
import msgspec
import viser
import websockets
import zstandard

TRIALS = 10
SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": TRIALS}
CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [1.0, -1.0, 1.0],
    "fov": 1.3,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": [0.0, 0.0, 0.3],
    "up_direction": [0.0, 0.0, 1.0],
}
"""viser counts a tab as connected once it has sent a camera."""


@contextmanager
def service(workdir: Path) -> Iterator[tuple[subprocess.Popen[bytes], str, int]]:
    """`ilcrc serve` with one worker on free ports: (process, API URL, viewer port), stopped on exit."""
    port, viewer_port = _free_port(), _free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("ILCRC_DATABASE_URL", "ILCRC_SOLUTIONS")}
    command = [
        sys.executable,
        "-m",
        "ilcrc.cli",
        "serve",
        "--port",
        str(port),
        "--viewer-port",
        str(viewer_port),
        "--db",
        str(workdir / "bench.db"),
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60.0
        while not _healthy(url):
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"ilcrc serve did not start (exit status {proc.poll()})")
            time.sleep(0.1)
        yield proc, url, viewer_port
    finally:
        proc.terminate()
        proc.wait(15.0)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def _healthy(url: str) -> bool:
    try:
        return httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200
    except httpx.TransportError:
        return False


class Tab:
    """One viewer tab on its own thread, counting the belt's pose updates. viser's wire format: 8 bytes raw
    size, 8 bytes compressed size, a zstd-compressed msgpack `{"messages": [...]}`, then array buffers."""

    def __init__(self, port: int, path: str) -> None:
        self.url = f"ws://127.0.0.1:{port}{path}"
        self.frames = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)
        self._thread.start()

    async def _run(self) -> None:
        protocol = websockets.Subprotocol(f"viser-v{viser.__version__}")
        async with websockets.connect(self.url, subprotocols=[protocol], max_size=None) as ws:
            await ws.send(msgspec.msgpack.encode(CAMERA))
            while not self._stop.is_set():
                try:
                    frame = await asyncio.wait_for(ws.recv(), 0.05)
                except TimeoutError:
                    continue
                except websockets.ConnectionClosed:
                    return
                if isinstance(frame, bytes):  # viser sends binary frames only
                    self.frames += len([m for m in _messages(frame) if _is_belt_pose(m)])

    def close(self) -> None:
        """Disconnect and wait for the thread."""
        self._stop.set()
        self._thread.join(5.0)


def _messages(frame: bytes) -> list[dict[str, object]]:
    raw, packed = int.from_bytes(frame[:8], "little"), int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + packed], max_output_size=raw)
    return list(msgspec.msgpack.decode(inner)["messages"])


def _is_belt_pose(message: dict[str, object]) -> bool:
    return message["type"] == "SetPositionMessage" and message["name"] == "/conveyor/belt"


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
            for k in itertools.cycle(range(1, TRIALS + 1)):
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
    return {
        "rps": len(ordered) / seconds,
        "p50": statistics.median(ordered),
        "p95": ordered[int(0.95 * len(ordered))],
        "cpu": 100 * (cpu_seconds(pid) - cpu) / seconds,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0)
    parser.add_argument("--tabs", type=int, default=2)
    parser.add_argument("--threads", type=int, default=4)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp, service(Path(tmp)) as (proc, url, viewer_port):
        with httpx.Client(base_url=url, timeout=30.0) as client:
            run_id = client.post("/api/runs", json={"spec": SPEC, "name": "bench"}).json()["id"]
            wait_done(client, run_id)
        pid = proc.pid
        idle = cpu_seconds(pid)
        time.sleep(2.0)
        idle = 100 * (cpu_seconds(pid) - idle) / 2.0
        alone = load_api(url, run_id, args.seconds, args.threads, pid)
        tabs = [Tab(viewer_port, f"/run/{run_id}/trial/{1 + i}") for i in range(args.tabs)]
        time.sleep(2.0)
        playing = cpu_seconds(pid)
        time.sleep(2.0)
        playing = 100 * (cpu_seconds(pid) - playing) / 2.0
        before, start = [tab.frames for tab in tabs], time.monotonic()
        shared = load_api(url, run_id, args.seconds, args.threads, pid)
        elapsed = time.monotonic() - start
        fps = [(tab.frames - n) / elapsed for tab, n in zip(tabs, before, strict=True)]
        for tab in tabs:
            tab.close()
    print(f"service CPU, idle: {idle:.1f} %; with {args.tabs} tab(s) playing and no requests: {playing:.1f} %")
    for label, row in (("API alone", alone), (f"API with {args.tabs} tab(s)", shared)):
        print(
            f"{label:<18} {row['rps']:7.1f} req/s  p50 {row['p50']:6.1f} ms  p95 {row['p95']:6.1f} ms"
            f"  service CPU {row['cpu']:5.1f} %"
        )
    print("viewer frames per second per tab, during that load: " + ", ".join(f"{f:.1f}" for f in fps))


if __name__ == "__main__":
    main()
