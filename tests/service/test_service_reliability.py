"""A lab server that never loses a run (issue 11), each property on a real `ilcrc serve` and a real SQLite file.

- a busy database file delays the service but never loses a run nor answers 500;
- run ids are never reused, so a new run never shows an old run's progress;
- every bad input is a 4xx with a body that strict JSON parsers read;
- a service that cannot start says why in one line, without a traceback;
- synchronous designs are admitted up to a limit (429 beyond it), so /api/health stays quick;
- cancelling right after submitting leaves no traceback in the log;
- under bench/load.py's load (bounded) nothing fails.
"""

from __future__ import annotations

import asyncio
import json
import select
import socket
import sqlite3
import statistics
import subprocess
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC, events, wait_status
from tests.support.live_server import LiveService, free_port, live_service, serve_command, service_env

pytestmark = pytest.mark.store  # ids, limits and locks as the store answers them

SCHEME = DEFAULT_SPEC["scheme"]
FINISHED = {"done", "failed", "cancelled"}
# 1000 trials of N = 1000 on one axis with noise (so each trial is new): about 2 s per run (measured on
# 2 cores), so it is still running when the test acts on it and finishes while the database is locked.
SLOW_SPEC: dict[str, Any] = {
    **DEFAULT_SPEC,
    "trials": 1000,
    "samples": 1000,
    "axes": {"x": {}},
    "noise": {"std": 1e-4, "seed": 1},
}
QUICK_SPEC: dict[str, Any] = {**DEFAULT_SPEC, "trials": 5, "axes": {"x": {}}}


def _strict_json(text: str) -> Any:
    """`json.loads` that rejects NaN and Infinity, as JSON.parse and most other parsers do."""

    def reject(constant: str) -> Any:
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=reject)


def _submit(url: str, spec: dict[str, Any]) -> dict[str, Any]:
    response = httpx.post(f"{url}/api/runs", json={"spec": spec}, timeout=30)
    assert response.status_code == 202, response.text
    return response.json()


# ---------------------------------------------------------------------------------------------------------
# A busy database file


BUSY_TIMEOUT_MS = 1_000
"""The service's busy timeout in this test (ILCRC_BUSY_TIMEOUT_MS; 10 s by default): a write gives up sooner, and
the lock need not be held as long for one to give up while it is held."""
LOCK_HOLD_S = BUSY_TIMEOUT_MS / 1000 + 8.0
"""8 s longer than the busy timeout: a write that starts in the lock's first 8 s gives up while it is held (the
runs are a trial in, so they end within ~2 s of the lock)."""


def _hold_exclusive_lock(db_path: Path, hold_s: float, locked: threading.Event) -> None:
    """Another program writing to the file: an exclusive transaction held for `hold_s` seconds."""
    db = sqlite3.connect(db_path, isolation_level=None, timeout=30)
    try:
        db.execute("BEGIN EXCLUSIVE")
        locked.set()
        time.sleep(hold_s)
        db.execute("ROLLBACK")
    finally:
        db.close()


def _reads_during(url: str, run_ids: list[int], lock: threading.Thread) -> list[tuple[str, int | str, str]]:
    """GET /api/runs and each /api/runs/{id} while `lock` holds the file: (path, status or exception, body)."""
    answers: list[tuple[str, int | str, str]] = []
    paths = ["/api/runs", *(f"/api/runs/{i}" for i in run_ids)]
    with httpx.Client(base_url=url, timeout=LOCK_HOLD_S + 15) as client:
        while lock.is_alive() and len(answers) < 200:
            path = paths[len(answers) % len(paths)]
            try:
                response = client.get(path)
                answers.append((path, response.status_code, response.text))
            except httpx.HTTPError as exc:
                answers.append((path, type(exc).__name__, str(exc)))
            time.sleep(0.2)
    return answers


@pytest.mark.slow
@pytest.mark.sqlite_file
def test_a_locked_database_delays_runs_but_loses_none(tmp_path):
    with live_service(tmp_path, workers=2, env={"ILCRC_BUSY_TIMEOUT_MS": str(BUSY_TIMEOUT_MS)}) as svc:
        run_ids = [_submit(svc.url, SLOW_SPEC)["id"] for _ in range(3)]
        _wait_progress(svc.url, run_ids[0], timeout=180)  # designed: its end (a write) comes within ~2 s
        locked = threading.Event()
        lock = threading.Thread(target=_hold_exclusive_lock, args=(svc.db_path, LOCK_HOLD_S, locked))
        lock.start()
        assert locked.wait(30), "could not lock the database file"
        answers = _reads_during(svc.url, run_ids, lock)
        lock.join()

        problems = [
            f"{path} answered {status} while the file was locked: {body[:200]}"
            for path, status, body in answers
            if status not in (200, 503)
        ]
        problems += [
            f"{path}: a 503 that does not name the database: {body[:200]}"
            for path, status, body in answers
            if status == 503 and not _names_database(body)
        ]

        runs = _settled(svc.url, run_ids, timeout=180)
        for run_id, run in runs.items():
            if run["status"] not in ("done", "failed") or (
                run["status"] == "failed" and "database" not in (run["error"] or "").lower()
            ):
                problems.append(f"run {run_id} is {run['status']} 180 s after the lock ended (error {run['error']!r})")
                continue
            closing = events(svc.url, run_id, timeout=30)[-1]
            if closing[0] != run["status"]:
                problems.append(f"run {run_id} is {run['status']}, its events end with {closing}")
        if "Traceback" in svc.log():
            problems.append(f"the server's log has a traceback: ...{svc.log()[-1500:]}")
        assert not problems, "\n".join(problems)


def _wait_progress(url: str, run_id: int, *, timeout: float) -> None:
    """Until the run reports its first trial (or has finished)."""
    deadline = time.monotonic() + timeout
    with httpx.Client(timeout=30) as client:  # one client: `httpx.get` builds a TLS context (~20 ms) each call
        while True:
            run = client.get(f"{url}/api/runs/{run_id}").json()
            if run["progress"]["trial"] > 0 or run["status"] in FINISHED:
                return
            assert time.monotonic() < deadline, f"run {run_id} reported no trial in {timeout} s"
            time.sleep(0.05)


def _names_database(body: str) -> bool:
    try:
        return "database" in str(_strict_json(body)["detail"]).lower()
    except (ValueError, KeyError, TypeError):
        return False


def _settled(url: str, run_ids: list[int], *, timeout: float) -> dict[int, dict[str, Any]]:
    """Each run once all are finished, or as they are after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    with httpx.Client(timeout=30) as client:
        while True:
            runs = {i: client.get(f"{url}/api/runs/{i}").json() for i in run_ids}
            if all(r["status"] in FINISHED for r in runs.values()) or time.monotonic() > deadline:
                return runs
            time.sleep(0.25)


# ---------------------------------------------------------------------------------------------------------
# Run ids


def _first_event(url: str, run_id: int) -> tuple[str, dict[str, Any]]:
    kind = "message"
    with httpx.stream("GET", f"{url}/api/runs/{run_id}/events", timeout=60) as response:
        assert response.status_code == 200
        for line in response.iter_lines():
            if line.startswith("event:"):
                kind = line.removeprefix("event:").strip()
            elif line.startswith("data:"):
                return kind, json.loads(line.removeprefix("data:"))
    raise AssertionError(f"run {run_id}: the event stream ended without an event")


@pytest.mark.slow
@pytest.mark.parametrize("delete_when", ["done", "running"])
def test_a_deleted_runs_id_is_never_given_again(service: LiveService, delete_when):
    url = service.url
    a = _submit(url, QUICK_SPEC if delete_when == "done" else SLOW_SPEC)
    if delete_when == "done":
        wait_status(url, a["id"], {"done"})
    else:
        _wait_progress(url, a["id"], timeout=180)
    assert httpx.delete(f"{url}/api/runs/{a['id']}", headers=CLIENT_HEADERS, timeout=30).status_code == 204

    b_spec = {**DEFAULT_SPEC, "trials": 37, "axes": {"y": {}}}
    b = _submit(url, b_spec)
    assert b["id"] > a["id"], f"run B got id {b['id']}, after deleted run A's {a['id']}"
    assert b["progress"]["trials"] == 37 and b["progress"]["trial"] == 0, b["progress"]
    kind, data = _first_event(url, b["id"])
    if kind == "progress":
        assert data["trials"] == 37, f"B's first event is another run's progress: {data}"
    else:
        assert kind == "done", (kind, data)
    assert wait_status(url, b["id"], FINISHED)["progress"] == {"trial": 37, "trials": 37}


@pytest.mark.slow
@pytest.mark.sqlite_file
def test_ids_grow_across_a_restart_after_deleting_the_newest(tmp_path):
    db_path = tmp_path / "ilcrc.db"
    with live_service(tmp_path / "first", db_path=db_path) as svc:
        a = _submit(svc.url, QUICK_SPEC)
        wait_status(svc.url, a["id"], FINISHED)
        assert httpx.delete(f"{svc.url}/api/runs/{a['id']}", headers=CLIENT_HEADERS).status_code == 204
    with live_service(tmp_path / "second", db_path=db_path) as svc:
        b = _submit(svc.url, QUICK_SPEC)
        assert b["id"] > a["id"], f"run {a['id']} was deleted, yet its id was given again after a restart"


# ---------------------------------------------------------------------------------------------------------
# Bad input


@pytest.fixture(scope="module")
def stored_run(service: LiveService) -> dict[str, Any]:
    """A finished run of the shared service, for the requests that need an existing id."""
    return wait_status(service.url, _submit(service.url, QUICK_SPEC)["id"], FINISHED)


@pytest.mark.parametrize("run_id", [2**63, 2**63 + 9, 10**30, -(2**63) - 1], ids=["2^63", "2^63+9", "10^30", "-2^63-1"])
@pytest.mark.parametrize(
    ("method", "suffix"),
    [
        ("GET", ""),
        ("DELETE", ""),
        ("PATCH", ""),
        ("GET", "/metrics"),
        ("GET", "/trials/1"),
        ("GET", "/events"),
        ("GET", "/export"),
        ("POST", "/cancel"),
        ("POST", "/clone"),
    ],
)
def test_an_id_beyond_64_bits_is_404_or_422(api, method, suffix, run_id):
    response = api.request(method, f"/runs/{run_id}{suffix}", json={} if method in ("PATCH", "POST") else None)
    assert response.status_code in (404, 422), response.text
    assert "detail" in _strict_json(response.text)


def test_a_trial_beyond_64_bits_is_404_or_422(api, stored_run):
    response = api.get(f"/runs/{stored_run['id']}/trials/{2**63}")
    assert response.status_code in (404, 422), response.text


@pytest.mark.parametrize("offset", [2**63, 10**30])
def test_an_offset_beyond_64_bits_is_422(api, offset):
    response = api.get("/runs", params={"offset": offset})
    assert response.status_code == 422, response.text
    assert _strict_json(response.text)["detail"][0]["loc"] == ["query", "offset"]


def test_a_limit_beyond_64_bits_is_capped_or_422(api):
    response = api.get("/runs", params={"limit": 2**63})
    assert response.status_code in (200, 422), response.text


SPEC_JSON = json.dumps({"scheme": SCHEME, "trials": 3, "axes": {"x": {}}})
NON_FINITE = ["NaN", "Infinity", "-Infinity"]


@pytest.mark.parametrize("constant", NON_FINITE)
@pytest.mark.parametrize(
    ("method", "path", "body"),
    [
        ("POST", "/runs", '{"spec": %(spec)s, "name": %(c)s}'),
        ("POST", "/runs", '{"spec": %(spec)s, "notes": %(c)s}'),
        ("POST", "/runs", '{"spec": %(spec)s, "tags": [%(c)s]}'),
        ("POST", "/runs", '{"spec": {"scheme": %(scheme)s, "trials": %(c)s}}'),
        ("POST", "/runs", '{"spec": {"scheme": %(scheme)s, "weights": {"q1": %(c)s, "q2": 1.0, "r": 1.0}}}'),
        ("POST", "/runs", '{"spec": {"scheme": %(scheme)s, "colour": %(c)s}}'),
        ("POST", "/runs", '{"spec": %(spec)s, "owner": %(c)s}'),
        ("PATCH", "/runs/{id}", '{"name": %(c)s}'),
        ("PATCH", "/runs/{id}", '{"notes": %(c)s}'),
        ("PATCH", "/runs/{id}", '{"tags": [%(c)s]}'),
        ("POST", "/runs/{id}/clone", '{"overrides": {"trials": %(c)s}}'),
        ("POST", "/runs/{id}/clone", '{"overrides": {"weights": {"q1": %(c)s, "q2": 1.0, "r": 1.0}}}'),
        ("POST", "/runs/{id}/clone", '{"overrides": %(c)s}'),
        ("POST", "/runs/{id}/clone", '{"name": %(c)s}'),
        ("POST", "/designs", '{"spec": {"scheme": %(scheme)s, "reference": [0.0, %(c)s]}}'),
    ],
    ids=[
        "name",
        "notes",
        "tags",
        "spec-trials",
        "spec-weight",
        "spec-unknown-field",
        "unknown-body-field",
        "patch-name",
        "patch-notes",
        "patch-tags",
        "clone-trials",
        "clone-weight",
        "clone-overrides",
        "clone-name",
        "design-reference",
    ],
)
def test_a_non_finite_number_is_422_in_strict_json(api, stored_run, method, path, body, constant):
    text = body % {"spec": SPEC_JSON, "scheme": json.dumps(SCHEME), "c": constant}
    response = api.request(
        method,
        path.replace("{id}", str(stored_run["id"])),
        content=text.encode(),
        headers={"content-type": "application/json"},
    )
    assert response.status_code == 422, response.text
    detail = _strict_json(response.text)["detail"]
    assert detail, response.text


def _chunks(total: int, size: int = 64 * 1024) -> Iterator[bytes]:
    """A JSON body of `total` bytes (a long `notes`), in pieces."""
    head, tail = b'{"spec": ' + SPEC_JSON.encode() + b', "notes": "', b'"}'
    yield head
    left = total - len(head) - len(tail)
    while left > 0:
        yield b"x" * min(size, left)
        left -= size
    yield tail


def _post_chunked(port: int, path: str, body: Iterator[bytes]) -> tuple[int, bytes]:
    """POST `body` with `Transfer-Encoding: chunked` (no Content-Length) over a plain socket; stop sending
    once the server answers (as a browser does), so that an early 413 is read, not lost to a reset."""
    head = (
        f"POST {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
        "Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
    ).encode()
    with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
        sock.sendall(head)
        try:
            for piece in body:
                if select.select([sock], [], [], 0)[0]:
                    break
                sock.sendall(b"%x\r\n%s\r\n" % (len(piece), piece))
            else:
                sock.sendall(b"0\r\n\r\n")
        except (BrokenPipeError, ConnectionResetError):
            pass  # the server answered and closed: read what it said
        answer = b""
        while len(answer) < 1024 * 1024:  # until the server closes (Connection: close)
            try:
                data = sock.recv(65536)
            except ConnectionResetError:  # after its answer, with unread body left: read what came
                break
            if not data:
                break
            answer += data
    status_line = answer.split(b"\r\n", 1)[0].split()
    assert len(status_line) >= 2, f"no HTTP answer: {answer[:200]!r}"
    return int(status_line[1]), answer.split(b"\r\n\r\n", 1)[-1]


def test_a_chunked_body_over_the_limit_is_413(api, service: LiveService):
    limit = api.get("/schemes").json()["server_limits"]["max_request_bytes"]
    status, body = _post_chunked(service.port, "/api/runs", _chunks(limit + 512 * 1024))
    assert status == 413, body[:300]
    assert api.get("/health").status_code == 200


# ---------------------------------------------------------------------------------------------------------
# Startup failures


def _not_a_database(tmp_path: Path) -> Path:
    path = tmp_path / "notes.db"
    path.write_text("these are my notes, not a database\n" * 200)
    return path


def _a_directory(tmp_path: Path) -> Path:
    path = tmp_path / "adir"
    path.mkdir()
    return path


def _under_a_file(tmp_path: Path) -> Path:
    """A path whose folder is a regular file: it cannot be created, even by root (the tests run as root,
    for whom a read-only folder is still writable)."""
    (tmp_path / "plain-file").write_text("x")
    return tmp_path / "plain-file" / "ilcrc.db"


@pytest.mark.slow
@pytest.mark.sqlite_file
@pytest.mark.parametrize(
    "make_path",
    [_a_directory, _not_a_database, _under_a_file],
    ids=["a-directory", "not-a-database", "under-a-file"],
)
def test_a_service_that_cannot_start_says_why_in_one_line(tmp_path, make_path):
    db = make_path(tmp_path)
    cmd = serve_command(port=free_port(), viewer_port=0, db_path=db, workers=1)
    env = service_env()
    try:
        done = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=180, env=env)
    except subprocess.TimeoutExpired as exc:
        raise AssertionError(f"ilcrc serve --db {db} was still running after 180 s: {exc.stdout!r}") from None
    output = done.stdout + done.stderr
    assert done.returncode != 0, output
    assert "Traceback" not in output, output
    last = [line for line in done.stderr.splitlines() if line.strip()][-1:]
    assert last and str(db) in last[0], f"the last line of stderr should name {db}:\n{output}"


# ---------------------------------------------------------------------------------------------------------
# Designs


# N = 1000 samples on one axis: the synchronous analysis takes seconds (docs/api.md: ~1 s at N = 200,
# ~26 s at N = 2000), long enough for the three requests to overlap.
BIG_DESIGN = {"spec": {"scheme": SCHEME, "samples": 1000, "axes": {"x": {}}}}
HEALTH_SHARE = 0.25
"""/api/health's slowest answer while designs run, as a share of the time one design takes: an answer that waited
for a design would take about as long as it (before designs ran in their own processes, health took up to
14.9 s). A share, not seconds: on a machine busy with other work both are slower alike (a load average of 6 once
stalled one answer of 385 for 0.785 s). bench/load.py measures the latency itself (p50, p99 per endpoint)."""


def test_designs_are_admitted_up_to_the_limit_and_health_stays_quick(service: LiveService):
    limits = httpx.get(f"{service.url}/api/schemes").json()["server_limits"]
    admitted = limits.get("design_concurrency", 1)
    with ThreadPoolExecutor(3) as pool:
        designs = [
            pool.submit(httpx.post, f"{service.url}/api/designs", json=BIG_DESIGN, timeout=180) for _ in range(3)
        ]
        health: list[float] = []
        with httpx.Client(timeout=30) as client:
            while not all(d.done() for d in designs) and len(health) < 3000:
                t0 = time.perf_counter()
                assert client.get(f"{service.url}/api/health").status_code == 200
                health.append(time.perf_counter() - t0)
                time.sleep(0.05)
        answers = [d.result() for d in designs]
    statuses = sorted(a.status_code for a in answers)
    problems = []
    if statuses != [200] * admitted + [429] * (3 - admitted):
        problems.append(f"3 designs at once (limit {admitted}) answered {statuses}")
    for answer in answers:
        if answer.status_code == 429:
            if not answer.headers.get("retry-after", "").isdigit():
                problems.append(f"a 429 without a Retry-After in seconds: {dict(answer.headers)}")
            if not _strict_json(answer.text).get("detail"):
                problems.append(f"a 429 without a detail: {answer.text[:200]}")
    design_s = max(answer.elapsed.total_seconds() for answer in answers if answer.status_code == 200)
    if max(health) >= HEALTH_SHARE * design_s:
        problems.append(
            f"/api/health took {max(health):.3f} s at most ({statistics.median(health):.3f} s median, over"
            f" {len(health)} answers) while a design took {design_s:.1f} s: it waited for the designs"
        )
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------------------------------------------------
# Cancel at once


@pytest.mark.slow
def test_cancelling_right_after_submitting_leaves_no_traceback(tmp_path):
    """Cancel (even rounds) or delete (odd rounds: DELETE cancels an active run first) each run at once."""
    with (
        live_service(tmp_path, workers=2) as svc,
        httpx.Client(base_url=f"{svc.url}/api", headers=CLIENT_HEADERS, timeout=30) as api,
    ):
        cancelled = []
        for round_ in range(20):
            run_id = api.post("/runs", json={"spec": DEFAULT_SPEC}).json()["id"]
            if round_ % 2 == 0:
                assert api.post(f"/runs/{run_id}/cancel").status_code in (200, 409)
                cancelled.append(run_id)
            else:
                assert api.delete(f"/runs/{run_id}").status_code == 204
        for run_id in cancelled:
            assert wait_status(svc.url, run_id, FINISHED, timeout=60)["status"] in ("cancelled", "done")
        quick = _submit(svc.url, QUICK_SPEC)["id"]  # the workers are free again
        assert wait_status(svc.url, quick, FINISHED, timeout=60)["status"] == "done"
        svc.stop()  # the whole log: the jobs thread's reports of the last cancelled workers' ends, and the stop
        assert "Traceback" not in svc.log(), svc.log()[-3000:]


# ---------------------------------------------------------------------------------------------------------
# Load


@pytest.mark.slow
def test_under_bounded_load_nothing_fails(tmp_path):
    from bench.load import LoadConfig, run_load

    # 45 readers: where issue 11 measured the stall (4.4 req/s, p50 10.2 s, 14 of 47 answered 500); with
    # 30 readers today's service answers everything, only slowly (p99 ~4 s on the shared 2 cores).
    config = LoadConfig(readers=45, runs=6, listeners=8, duration_s=8.0, grace_s=30.0, trials=50)
    with live_service(tmp_path, workers=2) as svc:
        report = asyncio.run(run_load(svc.url, config))
    assert report.errors == {}, report.error_examples
    assert report.runs_done == config.runs, report.run_statuses
    assert report.listeners_done == config.listeners
    assert report.mse_identical == report.mse_checked == config.runs, report.mse_mismatches
