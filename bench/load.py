"""Load on a real `ilcrc serve`: concurrent readers, submitted runs and SSE listeners, for a bounded time.

    .venv/bin/python bench/load.py                       # starts its own service (temp SQLite, --workers 2)
    .venv/bin/python bench/load.py --readers 10 --json   # machine-readable summary on stdout
    .venv/bin/python bench/load.py --url http://127.0.0.1:8000   # a service already running on loopback

What it does, all at once for `--duration` seconds:

- `--readers` tasks, each issuing one request after the other, cycling through GET /api/runs,
  /api/runs/{id}, /api/runs/{id}/metrics, /api/runs/{id}/trials/1 (of a run seen done), /api/health and
  /api/schemes;
- `--runs` runs submitted at the start (POST /api/runs; the seven variants of the paper in turn, each
  `--trials` trials on all three axes of the gantry);
- `--listeners` SSE streams (GET /api/runs/{id}/events), spread over those runs, each followed to its
  closing event.

Readers stop at the deadline; listeners and runs get `--grace` seconds more to finish, then every task still
open is cancelled, so the whole thing ends by itself. Afterwards each run that is done has its final MSE
compared (==, bit for bit) with `ilcrc.engine.run(spec)` run outside the service (a fresh process with one
BLAS thread, as the service's workers have).

Printed: requests served (responses received), errors by kind (an HTTP status >= 400, or the exception's
class), p50/p99 latency per endpoint, runs done out of submitted, listeners that received `done`, the MSE
check, the load average (os.getloadavg) at start and end, and (Linux, when the tool started the service or
`--pid` names it) the CPU the service's process spent per request served, which other work on the machine
does not change the way it changes latency. bench/load-figures.md has the figures of the
service before issue 11's fixes.
"""

from __future__ import annotations

import argparse
import asyncio
import ipaddress
import json
import os
import random
import socket
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from collections.abc import Awaitable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TypeVar
from urllib.parse import urlsplit

import httpx

__all__ = ["LoadConfig", "LoadReport", "LocalService", "cpu_seconds", "local_service", "main", "run_load"]

_REPO = Path(__file__).resolve().parents[1]
_VARIANTS = [
    {"mode": "ilc", "models": 2, "error_path": "current"},
    {"mode": "ilc", "models": 2, "error_path": "previous"},
    {"mode": "rc", "models": 2, "error_path": "current"},
    {"mode": "rc", "models": 2, "error_path": "previous"},
    {"mode": "rc", "models": 1, "error_path": "current"},
    {"mode": "ilc", "models": 1, "error_path": "current"},
    {"mode": "ilc", "models": 1, "error_path": "previous"},
]
_READS = ("runs", "run", "metrics", "trial", "health", "schemes")
_R = TypeVar("_R", httpx.Response, "_Answer")


@dataclass(frozen=True)
class LoadConfig:
    """How much load, for how long."""

    readers: int = 50
    runs: int = 15
    listeners: int = 20
    duration_s: float = 20.0
    grace_s: float = 10.0
    trials: int = 50
    request_timeout_s: float = 30.0
    seed: int = 1


@dataclass
class LoadReport:
    """What the service did under the load (see the module docstring)."""

    url: str
    config: dict[str, Any]
    elapsed_s: float = 0.0
    served: int = 0
    ok: int = 0
    errors: dict[str, int] = field(default_factory=dict)
    error_examples: dict[str, str] = field(default_factory=dict)
    latency: dict[str, dict[str, float]] = field(default_factory=dict)
    runs_submitted: int = 0
    runs_done: int = 0
    run_statuses: dict[str, int] = field(default_factory=dict)
    listeners: int = 0
    listeners_done: int = 0
    mse_checked: int = 0
    mse_identical: int = 0
    mse_mismatches: list[dict[str, Any]] = field(default_factory=list)
    loadavg_start: tuple[float, float, float] = (0.0, 0.0, 0.0)
    loadavg_end: tuple[float, float, float] = (0.0, 0.0, 0.0)
    service_cpu_s: float | None = None
    """CPU seconds (user + system, every thread) the service's process spent during the load, if known."""
    client_cpu_s: float = 0.0
    """CPU seconds this process (the load generator) spent during the load: it shares the machine's cores."""

    @property
    def error_count(self) -> int:
        return sum(self.errors.values())


def default_spec(index: int, trials: int) -> dict[str, Any]:
    """The `index`-th submitted run: a variant of the paper in turn, `trials` trials, the gantry's three axes."""
    return {"scheme": _VARIANTS[index % len(_VARIANTS)], "trials": trials}


def require_loopback(url: str) -> None:
    """Raise ValueError unless `url` is http(s) on a loopback address (this tool loads a server hard)."""
    parts = urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise ValueError(f"{url!r} is not an http URL")
    try:
        addresses = {info[4][0] for info in socket.getaddrinfo(parts.hostname, parts.port or 80)}
    except socket.gaierror as exc:
        raise ValueError(f"{parts.hostname!r} does not resolve: {exc}") from None
    if not all(ipaddress.ip_address(a.split("%")[0]).is_loopback for a in addresses):
        raise ValueError(f"{parts.hostname!r} is not a loopback address; this tool only loads local servers")


class _Stats:
    """Latencies per endpoint and outcomes, shared by every task (one event loop: no locks)."""

    def __init__(self) -> None:
        self.latency: dict[str, list[float]] = defaultdict(list)
        self.errors: Counter[str] = Counter()
        self.examples: dict[str, str] = {}
        self.served = 0
        self.ok = 0

    def response(self, endpoint: str, seconds: float, response: httpx.Response | _Answer) -> None:
        self.served += 1
        self.latency[endpoint].append(seconds)
        if response.status_code >= 400:
            kind = f"{endpoint} {response.status_code}"
            self.errors[kind] += 1
            self.examples.setdefault(kind, response.text[:200])
        else:
            self.ok += 1

    def failure(self, endpoint: str, exc: BaseException) -> None:
        kind = f"{endpoint} {type(exc).__name__}"
        self.errors[kind] += 1
        self.examples.setdefault(kind, str(exc)[:200])


@dataclass(frozen=True)
class _Answer:
    """A status and a body: what a reader keeps of a response."""

    status_code: int
    content: bytes

    @property
    def text(self) -> str:
        return self.content.decode(errors="replace")

    def json(self) -> Any:
        return json.loads(self.content)


class _ReaderConnection:
    """One reader's keep-alive HTTP/1.1 connection for its GETs, as a browser tab holds one: the status line,
    the headers and a Content-Length or chunked body. It costs the load generator about 0.2 ms of CPU per
    request where httpx.AsyncClient costs 6 to 7 ms, more than the service spends answering (4 ms); the two
    share the machine's cores, so with httpx at 100 readers the generator took a whole core and its own event
    loop's queue showed up as the service's latency."""

    def __init__(self, url: str, timeout_s: float) -> None:
        parts = urlsplit(url)
        self.host, self.port = parts.hostname or "127.0.0.1", parts.port or 80
        self.prefix = parts.path.rstrip("/")
        self.timeout_s = timeout_s
        self.streams: tuple[asyncio.StreamReader, asyncio.StreamWriter] | None = None

    async def get(self, path: str) -> _Answer:
        """GET `path`; a broken connection is closed (the next GET opens a new one) and raises OSError."""
        try:
            return await asyncio.wait_for(self._get(path), self.timeout_s)
        except (OSError, EOFError, ValueError, TimeoutError) as exc:
            self.close()
            raise OSError(f"GET {path}: {type(exc).__name__} {exc}") from exc

    async def _get(self, path: str) -> _Answer:
        if self.streams is None:
            self.streams = await asyncio.open_connection(self.host, self.port)
        reader, writer = self.streams
        writer.write(
            f"GET {self.prefix}{path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\n"
            "X-Requested-With: ilcrc\r\n\r\n".encode()
        )
        head = (await reader.readuntil(b"\r\n\r\n")).decode("latin-1").split("\r\n")
        status = int(head[0].split(" ", 2)[1])
        fields = (line.split(":", 1) for line in head[1:] if ":" in line)
        headers = {name.strip().lower(): value.strip() for name, value in fields}
        if headers.get("transfer-encoding", "").lower() == "chunked":
            chunks = []
            while size := int((await reader.readuntil(b"\r\n")).split(b";")[0], 16):
                chunks.append(await reader.readexactly(size + 2))
            await reader.readuntil(b"\r\n")
            body = b"".join(chunk[:-2] for chunk in chunks)
        else:
            body = await reader.readexactly(int(headers.get("content-length", "0")))
        if headers.get("connection", "").lower() == "close":
            self.close()
        return _Answer(status, body)

    def close(self) -> None:
        if self.streams is not None:
            self.streams[1].close()
            self.streams = None


class _Load:
    """The tasks of one load run against `url`."""

    def __init__(self, client: httpx.AsyncClient, config: LoadConfig) -> None:
        self.http = client
        self.config = config
        self.stats = _Stats()
        self.run_ids: list[int] = []
        self.specs: dict[int, dict[str, Any]] = {}
        self.done_ids: set[int] = set()
        self.listeners_done = 0
        self.deadline = 0.0

    async def call(self, endpoint: str, method: str, path: str, **kwargs: Any) -> httpx.Response | None:
        return await self._timed(endpoint, self.http.request(method, path, **kwargs))

    async def _timed(self, endpoint: str, request: Awaitable[_R]) -> _R | None:
        """The answer to `request` (not started until awaited here), timed and counted; None if it failed."""
        t0 = time.perf_counter()
        try:
            response = await request
        except (httpx.HTTPError, OSError) as exc:
            self.stats.failure(endpoint, exc)
            return None
        self.stats.response(endpoint, time.perf_counter() - t0, response)
        return response

    async def submit(self, index: int) -> None:
        spec = default_spec(index, self.config.trials)
        response = await self.call("POST /api/runs", "POST", "/api/runs", json={"spec": spec, "tags": ["load"]})
        if response is not None and response.status_code == 202:
            run_id = response.json()["id"]
            self.run_ids.append(run_id)
            self.specs[run_id] = spec

    async def reader(self, rng: random.Random) -> None:
        connection = _ReaderConnection(str(self.http.base_url), self.config.request_timeout_s)
        try:
            await self._read_until_the_deadline(connection, rng)
        finally:
            connection.close()

    async def _read_until_the_deadline(self, connection: _ReaderConnection, rng: random.Random) -> None:
        while time.monotonic() < self.deadline:
            kind = rng.choice(_READS)
            ids = sorted(self.done_ids) if kind == "trial" else self.run_ids
            if kind in ("run", "metrics", "trial") and not ids:
                kind = "runs"
            run_id = rng.choice(ids) if ids else 0
            path = {
                "runs": "/api/runs",
                "run": f"/api/runs/{run_id}",
                "metrics": f"/api/runs/{run_id}/metrics",
                "trial": f"/api/runs/{run_id}/trials/1",
                "health": "/api/health",
                "schemes": "/api/schemes",
            }[kind]
            endpoint = "GET " + {
                "runs": "/api/runs",
                "run": "/api/runs/{id}",
                "metrics": "/api/runs/{id}/metrics",
                "trial": "/api/runs/{id}/trials/1",
            }.get(kind, path)
            response = await self._timed(endpoint, connection.get(path))
            if (
                kind == "run"
                and response is not None
                and response.status_code == 200
                and response.json()["status"] == "done"
            ):
                self.done_ids.add(run_id)

    async def listener(self, run_id: int) -> None:
        endpoint = "SSE /api/runs/{id}/events (to the closing event)"
        t0 = time.perf_counter()
        kind = "message"
        try:
            async with self.http.stream("GET", f"/api/runs/{run_id}/events", timeout=None) as response:
                if response.status_code >= 400:
                    await response.aread()
                    self.stats.response(endpoint, time.perf_counter() - t0, response)
                    return
                async for line in response.aiter_lines():
                    if line.startswith("event:"):
                        kind = line.removeprefix("event:").strip()
                    elif line.startswith("data:") and kind != "progress":
                        break
                self.stats.response(endpoint, time.perf_counter() - t0, response)
        except httpx.HTTPError as exc:
            self.stats.failure(endpoint, exc)
            return
        if kind == "done":
            self.listeners_done += 1
            self.done_ids.add(run_id)
        elif kind not in ("failed", "cancelled"):
            self.stats.errors[f"{endpoint} ended without a closing event"] += 1


async def _final_runs(client: httpx.AsyncClient, run_ids: list[int]) -> dict[int, dict[str, Any]]:
    """The Run of every submitted id (after the load), or {} for one that could not be read."""
    out: dict[int, dict[str, Any]] = {}
    for run_id in run_ids:
        try:
            response = await client.get(f"/api/runs/{run_id}")
            out[run_id] = response.json() if response.status_code == 200 else {"status": f"HTTP {response.status_code}"}
        except httpx.HTTPError as exc:
            out[run_id] = {"status": type(exc).__name__}
    return out


async def _wait_finished(client: httpx.AsyncClient, run_ids: list[int], until: float) -> None:
    """Poll until every run has finished or `until` (monotonic) has passed."""
    while time.monotonic() < until:
        runs = await _final_runs(client, run_ids)
        if all(r.get("status") in ("done", "failed", "cancelled") for r in runs.values()):
            return
        await asyncio.sleep(0.25)


def _percentiles(values: list[float]) -> dict[str, float]:
    ordered = sorted(values)

    def at(q: float) -> float:
        return ordered[min(len(ordered) - 1, int(q * len(ordered)))]

    return {"n": len(ordered), "p50": at(0.50), "p99": at(0.99), "max": ordered[-1]}


# The engine run outside the service, configured as the service's workers are (one BLAS thread): a
# threaded BLAS sums in another order and can move the last digit (tests/service/test_service_runs.py).
_ENGINE = (
    "import json, sys; from ilcrc.engine import run; "
    "print(json.dumps([run(s).summary()['final_mse'] for s in json.load(sys.stdin)]))"
)


def engine_final_mse(specs: list[dict[str, Any]]) -> list[float]:
    """`ilcrc.engine.run(spec).summary()["final_mse"]` of each spec, in one fresh process with one BLAS thread."""
    env = {k: v for k, v in os.environ.items() if k != "ILCRC_SOLUTIONS"}
    env |= {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(_REPO / "backend"), env.get("PYTHONPATH")]))
    done = subprocess.run(
        [sys.executable, "-c", _ENGINE],
        input=json.dumps(specs),
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=300,
    )
    return [float(v) for v in json.loads(done.stdout)]


def _check_mse(report: LoadReport, runs: dict[int, dict[str, Any]], specs: dict[int, dict[str, Any]]) -> None:
    """Each done run's final MSE against the engine's for the same spec, compared with == (bit for bit)."""
    done = {run_id: run for run_id, run in runs.items() if run.get("status") == "done"}
    keys = sorted({json.dumps(specs[run_id], sort_keys=True) for run_id in done})
    expected = dict(zip(keys, engine_final_mse([json.loads(k) for k in keys]), strict=True)) if keys else {}
    for run_id, run in done.items():
        want = expected[json.dumps(specs[run_id], sort_keys=True)]
        got = run["summary"]["final_mse"]
        report.mse_checked += 1
        if got == want:
            report.mse_identical += 1
        else:
            report.mse_mismatches.append({"id": run_id, "service": got, "engine": want})


_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process `pid` (every thread), from /proc/PID/stat (Linux)."""
    with open(f"/proc/{pid}/stat") as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / _TICKS


async def run_load(url: str, config: LoadConfig = LoadConfig(), *, service_pid: int | None = None) -> LoadReport:
    """Load the service at `url` (loopback only) as `config` says; the report (with the CPU the process
    `service_pid` spent meanwhile, if given)."""
    require_loopback(url)
    report = LoadReport(url=url, config=asdict(config), loadavg_start=os.getloadavg())
    cpu_before = cpu_seconds(service_pid) if service_pid is not None else None
    client_cpu_before = time.process_time()
    tasks_limit = config.runs + config.listeners + 4  # the readers hold connections of their own
    limits = httpx.Limits(max_connections=tasks_limit, max_keepalive_connections=tasks_limit)
    timeout = httpx.Timeout(config.request_timeout_s)
    async with httpx.AsyncClient(
        base_url=url.rstrip("/"), limits=limits, timeout=timeout, headers={"X-Requested-With": "ilcrc"}
    ) as client:
        load = _Load(client, config)
        t0 = time.monotonic()
        load.deadline = t0 + config.duration_s
        hard_stop = load.deadline + config.grace_s
        rng = random.Random(config.seed)
        readers = [asyncio.create_task(load.reader(random.Random(rng.random()))) for _ in range(config.readers)]
        submits = [asyncio.create_task(load.submit(i)) for i in range(config.runs)]
        if submits:
            await asyncio.wait(submits, timeout=max(0.0, hard_stop - time.monotonic()))
        listen_to = [load.run_ids[i % len(load.run_ids)] for i in range(config.listeners)] if load.run_ids else []
        listeners = [asyncio.create_task(load.listener(run_id)) for run_id in listen_to]
        pending = [t for t in readers + listeners if not t.done()]
        if pending:
            _done, still = await asyncio.wait(pending, timeout=max(0.0, hard_stop - time.monotonic()))
            for task in still:
                task.cancel()
            unfinished = [t for t in listeners if t in still]
            if unfinished:
                load.stats.errors["SSE /api/runs/{id}/events no closing event before the hard stop"] += len(unfinished)
            await asyncio.gather(*still, return_exceptions=True)
        await _wait_finished(client, load.run_ids, hard_stop)
        report.elapsed_s = time.monotonic() - t0
        runs = await _final_runs(client, load.run_ids)
    report.loadavg_end = os.getloadavg()
    report.client_cpu_s = time.process_time() - client_cpu_before
    if service_pid is not None and cpu_before is not None:
        report.service_cpu_s = cpu_seconds(service_pid) - cpu_before
    report.served, report.ok = load.stats.served, load.stats.ok
    report.errors = dict(sorted(load.stats.errors.items()))
    report.error_examples = dict(sorted(load.stats.examples.items()))
    report.latency = {k: _percentiles(v) for k, v in sorted(load.stats.latency.items())}
    report.runs_submitted = config.runs
    report.run_statuses = dict(Counter(str(r.get("status")) for r in runs.values()))
    report.runs_done = report.run_statuses.get("done", 0)
    report.listeners, report.listeners_done = config.listeners, load.listeners_done
    _check_mse(report, runs, load.specs)
    return report


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@dataclass(frozen=True)
class LocalService:
    """A service `local_service` started: where it answers, and its process (for its CPU time)."""

    url: str
    pid: int


@contextmanager
def local_service(
    *, workers: int = 2, ready_timeout_s: float = 60.0, settings: dict[str, str] | None = None
) -> Iterator[LocalService]:
    """`ilcrc serve` on a free loopback port with a temporary SQLite file (and solution store beside it); yields
    it once it answers, stops it on exit. `settings` adds ILCRC_* variables (bench/sweep.py's
    ILCRC_DASK_SCHEDULER). bench/service_latency.py and bench/read_cost.py use it too."""
    with tempfile.TemporaryDirectory(prefix="ilcrc-load-") as tmp:
        port = _free_port()
        env = {k: v for k, v in os.environ.items() if not k.startswith("ILCRC_")}  # a fresh database and store
        env |= settings or {}
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(_REPO / "backend"), env.get("PYTHONPATH")]))
        cmd = [
            sys.executable,
            "-m",
            "ilcrc.cli",
            "serve",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--viewer-port",
            "0",
            "--db",
            str(Path(tmp) / "ilcrc.db"),
            "--workers",
            str(workers),
        ]
        log = (Path(tmp) / "serve.log").open("wb")
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
        url = f"http://127.0.0.1:{port}"
        try:
            deadline = time.monotonic() + ready_timeout_s
            while True:
                if proc.poll() is not None:
                    raise RuntimeError(f"ilcrc serve exited with {proc.returncode}")
                try:
                    if httpx.get(f"{url}/api/health", timeout=1.0).status_code == 200:
                        break
                except httpx.TransportError:
                    pass
                if time.monotonic() > deadline:
                    raise RuntimeError(f"ilcrc serve did not answer within {ready_timeout_s} s")
                time.sleep(0.1)
            yield LocalService(url, proc.pid)
        finally:
            proc.terminate()
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            log.close()


def _print(report: LoadReport) -> None:
    c = report.config
    print(
        f"ilcrc load on {report.url}: {c['readers']} readers, {c['runs']} runs of {c['trials']} trials, "
        f"{c['listeners']} SSE listeners, {c['duration_s']:g} s (+{c['grace_s']:g} s grace)"
    )
    print(f"load average at start {report.loadavg_start[0]:.2f}, at end {report.loadavg_end[0]:.2f} (1 min)")
    if report.service_cpu_s is not None and report.served:
        per_request = 1e3 * report.service_cpu_s / report.served
        print(f"service CPU: {report.service_cpu_s:.1f} s in all, {per_request:.2f} ms per request served")
    if report.served:
        per_request = 1e3 * report.client_cpu_s / report.served
        print(f"load generator CPU: {report.client_cpu_s:.1f} s in all, {per_request:.2f} ms per request served")
    rate = report.served / report.elapsed_s if report.elapsed_s else 0.0
    print(
        f"requests served: {report.served} in {report.elapsed_s:.1f} s ({rate:.1f} req/s), {report.ok} ok, "
        f"{report.error_count} errors"
    )
    for kind, count in report.errors.items():
        example = report.error_examples.get(kind, "")
        print(f"  {count:6d}  {kind}" + (f"   e.g. {example[:100]!r}" if example else ""))
    print(f"{'endpoint':52s} {'n':>6s} {'p50 s':>8s} {'p99 s':>8s} {'max s':>8s}")
    for endpoint, p in report.latency.items():
        print(f"{endpoint:52s} {p['n']:6d} {p['p50']:8.3f} {p['p99']:8.3f} {p['max']:8.3f}")
    print(f"runs done: {report.runs_done} of {report.runs_submitted} submitted {report.run_statuses}")
    print(f"SSE listeners that received done: {report.listeners_done} of {report.listeners}")
    print(
        f"final MSE bit-identical to ilcrc.engine.run(spec): {report.mse_identical} of {report.mse_checked} "
        f"done runs" + (f"; mismatches {report.mse_mismatches}" if report.mse_mismatches else "")
    )


def main(argv: list[str] | None = None) -> int:
    """Parse the options, run the load (starting a service unless --url is given), print the report."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--url", help="a service already running on loopback (default: start one)")
    parser.add_argument("--pid", type=int, help="with --url: the service's process, to report its CPU per request")
    parser.add_argument("--workers", type=int, default=2, help="--workers of the service this tool starts")
    defaults = LoadConfig()
    parser.add_argument("--readers", type=int, default=defaults.readers)
    parser.add_argument("--runs", type=int, default=defaults.runs)
    parser.add_argument("--listeners", type=int, default=defaults.listeners)
    parser.add_argument("--duration", type=float, default=defaults.duration_s, help="seconds of reading")
    parser.add_argument("--grace", type=float, default=defaults.grace_s, help="seconds more for runs to finish")
    parser.add_argument("--trials", type=int, default=defaults.trials)
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    args = parser.parse_args(argv)
    config = LoadConfig(
        readers=args.readers,
        runs=args.runs,
        listeners=args.listeners,
        duration_s=args.duration,
        grace_s=args.grace,
        trials=args.trials,
    )
    if args.url:
        try:
            require_loopback(args.url)
            httpx.get(f"{args.url.rstrip('/')}/api/health", timeout=10).raise_for_status()
        except ValueError as exc:
            parser.error(str(exc))
        except httpx.HTTPError as exc:
            parser.error(f"no ilcrc service answers at {args.url}: {exc}")
        report = asyncio.run(run_load(args.url, config, service_pid=args.pid))
    else:
        with local_service(workers=args.workers) as service:
            report = asyncio.run(run_load(service.url, config, service_pid=service.pid))
    if args.json:
        print(json.dumps(asdict(report), indent=2))
    else:
        _print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
