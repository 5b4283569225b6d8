"""The store fails under runs in flight and comes back (issue 25): a real `ilcrc serve`, a real PostgreSQL that is
stopped (`pg_ctl stop -m fast`) and started again, a real SQLite file on a small tmpfs that is filled up and
freed (SQLITE_FULL from the kernel's ENOSPC, as on a full lab disk).

Each scenario: runs in flight (single runs and a sweep's), the store goes while their results come in, and
comes back. With the default patience every run ends `done`; with a patience shorter than the outage the runs
whose results waited too long end `failed` saying why. Either way every event stream followed ends with the
run's final status, the sweep ends `done` (its slots came back), and nothing is left `running`. Meanwhile
requests that need the store are answered with JSON naming the cause (503 with Retry-After, 507 for the full
disk) and the keep-alive connection they came on keeps working.

Why a tmpfs and not `PRAGMA max_page_count`: that pragma holds for the connection that sets it, and the
service's connections are its own, so the test could only set it through a hook in the service. A tmpfs of
64 MB (room for the runs' results once freed), filled by the test with a file until the kernel says ENOSPC,
is the real thing; it needs the right to mount (root, as scripts/test.sh runs), and the test fails saying
so without it.
"""

from __future__ import annotations

import errno
import http.client
import json
import os
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest

from ilcrc.client import parse_sse
from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC
from tests.support.live_server import LiveService, live_service
from tests.support.postgres import postgres_server

pytestmark = pytest.mark.slow  # left out of --quick: live services through outages and a full disk

# 400 trials of N = 500 on one axis: a result of ~5 MB of signals, which cannot fit in the filled tmpfs.
POINT: dict[str, Any] = {
    **DEFAULT_SPEC,
    "trials": 400,
    "samples": 500,
    "axes": {"x": {}},
    "noise": {"std": 1e-4, "seed": 1},
}
# The two single runs, each trial slowed by friction (the rig's per-sample loop), so that they are still
# computing when the store goes, whose stop begins once both have reported a trial. Without friction the trials
# are computed together and reported at the end: 0.05 s from the first report to the result on a quiet core,
# which once ended both runs before the stop did. With it, 1.1 s a run in process, 0.45-0.6 s after the first
# report. The sweep's points queue behind them (two workers) and need no friction.
SPEC: dict[str, Any] = {**POINT, "rig": {"friction": {}}}
SWEEP = {"spec": POINT, "grid": {"weights.q1": [0.1, 1.0, 10.0]}, "name": "outage"}
FINISHED = {"done", "failed", "cancelled"}
NOT_STORED = "could not be stored"
MET, GAVE_UP = "its result could not be stored", "its result could not be stored:"
"""What the service logs when a run's result first meets the fault, and when it gives up on it (both as the
service before issue 25 logged them, so the test fails there at its end, not at a wait)."""
WAIT_S = 25.0


class Follower(threading.Thread):
    """Follows `GET /api/runs/{id}/events` to its end: every (event, data), and `progressed` once a trial came."""

    def __init__(self, url: str, run_id: int) -> None:
        super().__init__(daemon=True)
        self.url, self.run_id = url, run_id
        self.seen: list[tuple[str, dict[str, Any]]] = []
        self.progressed = threading.Event()
        self.error: Exception | None = None

    def run(self) -> None:
        try:
            with httpx.stream("GET", f"{self.url}/api/runs/{self.run_id}/events", timeout=60) as response:
                for kind, data in parse_sse(response.iter_lines()):
                    self.seen.append((kind, data))
                    if kind == "progress":
                        self.progressed.set()
        except Exception as exc:  # reported by the test with what the stream saw
            self.error = exc
        self.progressed.set()

    def computed(self) -> bool:
        """The worker reported its last trial (its result is on its way to the store), or the stream ended."""
        return not self.is_alive() or any(k == "progress" and d["trial"] == d["trials"] for k, d in self.seen)


def _until(check: Callable[[], Any], what: str, timeout_s: float = WAIT_S) -> Any:
    deadline = time.monotonic() + timeout_s
    while not (value := check()):
        if time.monotonic() > deadline:
            raise AssertionError(f"not so after {timeout_s} s: {what}")
        time.sleep(0.05)
    return value


def _start_runs(svc: LiveService) -> tuple[list[int], int, list[Follower]]:
    """Two single runs and a three-point sweep; the single runs' streams followed until both report a trial."""
    with httpx.Client(base_url=f"{svc.url}/api", headers=CLIENT_HEADERS, timeout=30) as api:
        singles = []
        for _ in range(2):
            created = api.post("/runs", json={"spec": SPEC})
            assert created.status_code == 202, created.text
            singles.append(created.json()["id"])
        sweep = api.post("/sweeps", json=SWEEP)
        assert sweep.status_code == 202, sweep.text
    followers = [Follower(svc.url, run_id) for run_id in singles]
    for follower in followers:
        follower.start()
    for follower in followers:
        assert follower.progressed.wait(WAIT_S), f"run {follower.run_id} reported no trial: {svc.log()[-2000:]}"
    return singles, sweep.json()["id"], followers


def _answers_while_down(svc: LiveService, status: int, cause: str, *, reads: bool) -> list[str]:
    """A submission (and a read if `reads`) on one keep-alive connection are `status` JSON naming `cause`
    (503: with Retry-After), and the connection still answers the next request (/api/health): the problems."""
    problems = []
    connection = http.client.HTTPConnection("127.0.0.1", svc.port, timeout=30)
    try:
        requests = [("GET", "/api/runs", None)] if reads else []
        for method, path, body in [*requests, ("POST", "/api/runs", json.dumps({"spec": SPEC}))]:
            connection.request(method, path, body=body, headers={"Content-Type": "application/json"})
            sock = connection.sock
            response = connection.getresponse()
            text = response.read().decode()
            if response.status != status or response.getheader("content-type") != "application/json":
                problems.append(f"{method} {path} answered {response.status} {response.getheader('content-type')}")
            elif cause not in json.loads(text)["detail"]:
                problems.append(f"{method} {path}: the answer does not name {cause!r}: {text}")
            if status == 503 and not (response.getheader("retry-after") or "").isdigit():
                problems.append(f"{method} {path}: a 503 without Retry-After in seconds: {response.getheaders()}")
            connection.request("GET", "/api/health")
            health = connection.getresponse()
            health.read()
            if health.status != 200 or connection.sock is not sock:
                problems.append(f"after {method} {path} the connection was not kept (health {health.status})")
    finally:
        connection.close()
    return problems


def _outcome(svc: LiveService, singles: list[int], sweep_id: int, followers: list[Follower]) -> dict[str, Any]:
    """Once the sweep and every run have ended: their states, and the problems seen on the way."""
    with httpx.Client(base_url=f"{svc.url}/api", timeout=30) as api:

        def ended() -> dict[str, Any] | None:
            sweep = api.get(f"/sweeps/{sweep_id}").json()
            ids = singles + [point["run_id"] for point in sweep.get("points") or []]
            runs = {i: api.get(f"/runs/{i}").json() for i in ids if i is not None}
            busy = sweep["status"] == "running" or any(run["status"] not in FINISHED for run in runs.values())
            return None if busy else {"sweep": sweep, "runs": runs}

        try:
            state = _until(ended, "the sweep and every run ended", timeout_s=60)
        except AssertionError as exc:
            raise AssertionError(f"{exc}\n{svc.log()[-3000:]}") from None
    problems = []
    for follower in followers:
        follower.join(timeout=WAIT_S)
        status = state["runs"][follower.run_id]["status"]
        if follower.is_alive() or follower.error or not follower.seen or follower.seen[-1][0] != status:
            problems.append(
                f"run {follower.run_id} is {status}; its stream saw {follower.seen[-2:]} "
                f"(still open: {follower.is_alive()}, error: {follower.error!r})"
            )
    if state["sweep"]["status"] != "done":
        problems.append(f"the sweep ended {state['sweep']['status']}: {state['sweep']['progress']}")
    if "Traceback" in svc.log():
        problems.append(f"the service's log has a traceback: ...{svc.log()[-3000:]}")
    state["problems"] = problems
    return state


def _check(state: dict[str, Any], *, patience_ran_out: bool) -> None:
    problems = state["problems"]
    statuses = {run_id: (run["status"], run["error"]) for run_id, run in state["runs"].items()}
    if patience_ran_out:
        failed = [error for status, error in statuses.values() if status == "failed"]
        if not failed:
            problems.append(f"no run failed although its result waited longer than the patience: {statuses}")
        problems += [f"a run failed without saying why: {error!r}" for error in failed if NOT_STORED not in error]
        problems += [f"run {i} ended {s}" for i, (s, _) in statuses.items() if s not in ("done", "failed")]
    else:
        problems += [f"run {i} ended {s} ({e})" for i, (s, e) in statuses.items() if s != "done"]
    assert not problems, "\n".join(problems)


def _wait_log(svc: LiveService, text: str) -> None:
    _until(lambda: text in svc.log(), f"the log says {text!r}: ...{svc.log()[-2000:]}")


# ---------------------------------------------------------------------------------------------------------
# PostgreSQL stopped and started


@pytest.mark.parametrize("patience_ran_out", [False, True], ids=["back-in-time", "past-the-patience"])
def test_runs_in_flight_survive_postgresql_stopping_and_starting(tmp_path, patience_ran_out):
    env = {"ILCRC_STORE_PATIENCE_S": "0.5"} if patience_ran_out else {}
    with (
        postgres_server() as pg,
        live_service(tmp_path, workers=2, database_url=pg.new_database(), env=env) as svc,
    ):
        singles, sweep_id, followers = _start_runs(svc)
        pg.stop()
        try:
            problems = _answers_while_down(svc, 503, "database", reads=True)
            _until(lambda: all(f.computed() for f in followers), "both runs computed every trial")
            _wait_log(svc, GAVE_UP if patience_ran_out else MET)
        finally:
            pg.start()
        state = _outcome(svc, singles, sweep_id, followers)
    state["problems"] += problems
    _check(state, patience_ran_out=patience_ran_out)


# ---------------------------------------------------------------------------------------------------------
# SQLite on a full disk


@contextmanager
def _small_disk(folder: Path, size_mb: int = 64) -> Iterator[Path]:
    """A tmpfs of `size_mb` MB mounted on `folder`; pytest.fail if it cannot be mounted."""
    folder.mkdir()
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size_mb}m", "tmpfs", str(folder)], capture_output=True, text=True
    )
    if mounted.returncode != 0:
        pytest.fail(f"a full-disk test needs to mount a tmpfs (root; scripts/test.sh runs as root): {mounted.stderr}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def _fill(disk: Path) -> Path:
    """Write a file on `disk` until the kernel refuses (ENOSPC); the file."""
    filler = disk / "filler"
    block = b"\0" * (256 * 1024)
    with filler.open("wb", buffering=0) as out:
        try:
            while True:
                out.write(block)
        except OSError as exc:
            if exc.errno != errno.ENOSPC:
                raise
    with filler.open("ab", buffering=0) as out:  # the last partial block
        try:
            while True:
                out.write(b"\0" * 512)
        except OSError as exc:
            if exc.errno != errno.ENOSPC:
                raise
    return filler


@pytest.mark.sqlite_file
@pytest.mark.parametrize("patience_ran_out", [False, True], ids=["freed-in-time", "past-the-patience"])
def test_runs_in_flight_survive_a_full_disk_under_sqlite(tmp_path, patience_ran_out):
    env = {"ILCRC_SOLUTIONS_DIR": str(tmp_path / "solutions")}  # the remembered solutions off the small disk
    if patience_ran_out:
        env["ILCRC_STORE_PATIENCE_S"] = "0.5"
    with (
        _small_disk(tmp_path / "disk") as disk,
        live_service(tmp_path, workers=2, db_path=disk / "ilcrc.db", env=env) as svc,
    ):
        singles, sweep_id, followers = _start_runs(svc)
        filler = _fill(disk)
        try:
            _until(lambda: all(f.computed() for f in followers), "both runs computed every trial")
            _wait_log(svc, GAVE_UP if patience_ran_out else MET)
        finally:
            os.unlink(filler)
        state = _outcome(svc, singles, sweep_id, followers)
    _check(state, patience_ran_out=patience_ran_out)


@pytest.mark.sqlite_file
def test_a_submission_on_a_full_disk_is_a_507_and_the_connection_stays_open(tmp_path):
    """On a service that has stored nothing yet (so its write-ahead log has no room left over from earlier
    transactions, which a small write could reuse on a full disk), a submission needs new space: 507."""
    env = {"ILCRC_SOLUTIONS_DIR": str(tmp_path / "solutions")}
    with (
        _small_disk(tmp_path / "disk", size_mb=8) as disk,
        live_service(tmp_path, workers=1, db_path=disk / "ilcrc.db", env=env) as svc,
    ):
        filler = _fill(disk)
        try:
            problems = _answers_while_down(svc, 507, "disk is full", reads=False)
            listed = httpx.get(f"{svc.url}/api/runs", timeout=30)
            if listed.status_code != 200:  # reads need no room
                problems.append(f"GET /api/runs on a full disk answered {listed.status_code}: {listed.text[:200]}")
        finally:
            os.unlink(filler)
        created = httpx.post(f"{svc.url}/api/runs", json={"spec": SPEC}, headers=CLIENT_HEADERS, timeout=30)
        if created.status_code != 202:
            problems.append(f"once there was room, a submission answered {created.status_code}: {created.text[:200]}")
        if "Traceback" in svc.log():
            problems.append(f"the service's log has a traceback: ...{svc.log()[-3000:]}")
    assert not problems, "\n".join(problems)
