"""Cancel, stop and crash-restart against a real service with one worker (so a freed slot is observable)."""

from __future__ import annotations

import os
import signal
import sqlite3
import sys
from pathlib import Path

import httpx
import pytest

from ilcrc.engine import run
from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC, LONG_SPEC, events, wait_status
from tests.support.live_server import live_service, start_service

# reads the stopped service's SQLite file and restarts on it
# slow, left out of --quick: live services stopped, killed, restarted
pytestmark = [pytest.mark.store, pytest.mark.sqlite_file, pytest.mark.slow]

# 1000 trials of a 400-sample RC run: still running when it is cancelled or killed.
SLOW_SPEC = {
    "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
    "samples": 400,
    "trials": 1000,
    "axes": {"x": {}},
}
QUICK_SPEC = {**DEFAULT_SPEC, "trials": 3, "axes": {"z": {}}}


def _submit(url: str, spec: dict) -> int:
    response = httpx.post(f"{url}/api/runs", json={"spec": spec}, timeout=30)
    assert response.status_code == 202, response.text
    return response.json()["id"]


def test_cancel_running_runs_and_free_the_worker(tmp_path):
    with live_service(tmp_path, workers=1) as svc:
        slow = _submit(svc.url, SLOW_SPEC)
        wait_status(svc.url, slow, {"running"})
        waiting = _submit(svc.url, SLOW_SPEC)
        answer = httpx.post(f"{svc.url}/api/runs/{waiting}/cancel", headers=CLIENT_HEADERS, timeout=30)
        assert answer.json()["status"] == "cancelled"
        assert events(svc.url, waiting) == [("cancelled", {"status": "cancelled"})]
        cancelled = httpx.post(f"{svc.url}/api/runs/{slow}/cancel", headers=CLIENT_HEADERS, timeout=30)
        assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
        assert cancelled.json()["finished_at"] is not None and cancelled.json()["summary"] is None
        assert events(svc.url, slow) == [("cancelled", {"status": "cancelled"})]
        assert httpx.post(f"{svc.url}/api/runs/{slow}/cancel", headers=CLIENT_HEADERS).status_code == 409

        # the one worker was stopped (terminated after the grace time, as the design does not poll)
        many = _submit(svc.url, LONG_SPEC)  # the cancel arrives while its trials are being simulated
        with httpx.stream("GET", f"{svc.url}/api/runs/{many}/events", timeout=120) as stream:
            lines = stream.iter_lines()
            for line in lines:
                if line.startswith("event: progress"):
                    break
            assert (
                httpx.post(f"{svc.url}/api/runs/{many}/cancel", headers=CLIENT_HEADERS, timeout=30).status_code == 200
            )
            rest = [line for line in lines if line.startswith("event:")]
        assert rest[-1] == "event: cancelled"
        run = httpx.get(f"{svc.url}/api/runs/{many}").json()
        assert run["status"] == "cancelled" and run["progress"]["trial"] == 0
        assert httpx.get(f"{svc.url}/api/runs/{many}/metrics").json()["trials_done"] == 0

        quick = _submit(svc.url, QUICK_SPEC)
        assert wait_status(svc.url, quick, {"done", "failed"}, timeout=60)["status"] == "done"


def test_kill_mid_run_and_restart(tmp_path):
    svc = start_service(tmp_path, workers=1)
    try:
        done = _submit(svc.url, QUICK_SPEC)
        wait_status(svc.url, done, {"done"})
        metrics_before = httpx.get(f"{svc.url}/api/runs/{done}/metrics").json()
        trial_before = httpx.get(f"{svc.url}/api/runs/{done}/trials/3").json()
        running = _submit(svc.url, SLOW_SPEC)
        wait_status(svc.url, running, {"running"})
        queued = _submit(svc.url, QUICK_SPEC)
        assert httpx.get(f"{svc.url}/api/runs/{queued}").json()["status"] == "queued"
    finally:
        svc.kill()

    with sqlite3.connect(svc.db_path) as db:  # what the killed service left
        assert db.execute("SELECT status FROM runs WHERE id = ?", (running,)).fetchone() == ("running",)
    with live_service(tmp_path / "again", workers=1, db_path=svc.db_path) as again:
        # the run the kill interrupted is queued again, from its first trial, before the one queued after it
        assert wait_status(again.url, queued, {"done", "failed"}, timeout=120)["status"] == "done"
        rerun = wait_status(again.url, running, {"done", "failed"}, timeout=120)
        assert rerun["status"] == "done" and rerun["error"] is None
        assert httpx.get(f"{again.url}/api/runs/{running}/metrics").json()["trials_done"] == SLOW_SPEC["trials"]
        assert httpx.get(f"{again.url}/api/runs/{done}/metrics").json() == metrics_before
        assert httpx.get(f"{again.url}/api/runs/{done}/trials/3").json() == trial_before
        statuses = [r["status"] for r in httpx.get(f"{again.url}/api/runs").json()["data"]]
        assert "running" not in statuses and "queued" not in statuses


def _grandchildren(pid: int) -> list[int]:
    """Processes whose parent is a child of `pid` (the forkserver's: the run workers), from /proc."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    children = {p for p, parent in parents.items() if parent == pid}
    return [p for p, parent in parents.items() if parent in children]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_worker_fails_its_run_with_the_reason_and_is_replaced(tmp_path):
    with live_service(tmp_path, workers=1) as svc:
        warm = _submit(svc.url, QUICK_SPEC)
        assert wait_status(svc.url, warm, {"done", "failed"})["status"] == "done"
        (worker,) = _grandchildren(svc.proc.pid)  # one warm worker, alive between runs
        slow = _submit(svc.url, SLOW_SPEC)
        wait_status(svc.url, slow, {"running"})
        os.kill(worker, signal.SIGKILL)
        failed = wait_status(svc.url, slow, {"done", "failed", "cancelled"}, timeout=30)
        assert failed["status"] == "failed"
        assert failed["error"] == f"the worker process ended unexpectedly (exit code -{signal.SIGKILL})"
        after = _submit(svc.url, QUICK_SPEC)
        assert wait_status(svc.url, after, {"done", "failed"}, timeout=60)["status"] == "done"
        assert _grandchildren(svc.proc.pid) not in ([], [worker])


def test_workers_warm_up_before_the_service_answers_and_keep_nothing_of_it(tmp_path):
    """The first run after a start is cold (the warm-up's Riccati solutions are forgotten, none is stored)
    and has the engine's numbers, bit for bit."""
    with live_service(tmp_path, workers=2) as svc:
        store = svc.db_path.parent / "solutions"
        assert sorted(store.glob("*.npz")) == []
        run_id = _submit(svc.url, QUICK_SPEC)
        stored = wait_status(svc.url, run_id, {"done", "failed"}, timeout=60)
        assert stored["status"] == "done", stored["error"]
        assert stored["summary"]["final_mse"] == run(QUICK_SPEC).summary()["final_mse"]
        assert len(sorted(store.glob("*.npz"))) == 2  # the run's own: its state feedback and its estimator


def _nice(pid: int) -> int:
    with open(f"/proc/{pid}/stat") as stat:
        return int(stat.read().rsplit(")", 1)[1].split()[16])  # field 19 of proc(5)


def test_run_workers_yield_the_cpu_to_the_service(tmp_path):
    """With every CPU busy computing runs the API must still answer: the workers run at a lower priority."""
    with live_service(tmp_path, workers=2, env={"ILCRC_WORKER_NICE": "7"}) as svc:
        workers = _grandchildren(svc.proc.pid)
        assert len(workers) == 2
        assert [_nice(pid) for pid in workers] == [min(_nice(svc.proc.pid) + 7, 19)] * 2
