"""Runs on a real Dask cluster (tests/dask/conftest.py) through a real `ilcrc serve` started with
ILCRC_DASK_SCHEDULER: they finish, survive a killed worker exactly once, give the local pool's numbers to
the bit, and can be cancelled queued or running."""

from __future__ import annotations

import os
import signal
import sqlite3
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import psutil
import pytest
from distributed import Client, LocalCluster

from ilcrc.service.settings import Settings
from tests.support.api import CLIENT_HEADERS, DEFAULT_SPEC, LONG_SPEC, assert_reported_live, events, wait_status
from tests.support.live_server import LiveService, live_service
from tests.support.studies import until

pytestmark = pytest.mark.slow  # left out of --quick: a Dask LocalCluster and a live service

ENDED = {"done", "failed", "cancelled"}
# Three axes, 200 trials (about 0.1 s of computing), a q1 of its own per run (so no two designs are the same).
POINT = {**DEFAULT_SPEC, "trials": 200}
# A long design (it does not poll for a stop): still designing when its cancel's grace time (2 s) is over, on a
# busy machine too. Three axes at N = 2000 design in 4.4 s calm; one axis at N = 1500 took 1.9 s, about the grace
# itself, so on a busy clone it could end before the grace did, and then no restart is due.
LONG_DESIGN_SPEC = {
    "scheme": {"mode": "rc", "models": 2, "error_path": "current"},
    "samples": 2000,
    "axes": {"x": {}, "y": {}, "z": {}},
}


def _point(i: int) -> dict:
    return {**POINT, "weights": {"q1": 0.01 * 1.1**i, "q2": 0.01, "r": 1.0}}


@pytest.fixture(scope="module")
def service(cluster: LocalCluster, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    env = {"ILCRC_DASK_SCHEDULER": cluster.scheduler_address}
    with live_service(tmp_path_factory.mktemp("dask-service"), env=env) as svc:
        yield svc


def _submit(url: str, spec: dict) -> int:
    response = httpx.post(f"{url}/api/runs", json={"spec": spec}, timeout=30)
    assert response.status_code == 202, response.text
    return response.json()["id"]


def _worker_pids(client: Client) -> dict[str, int]:
    return client.run(os.getpid)


def _wait_workers(client: Client, n: int, timeout: float = 60.0) -> None:
    client.wait_for_workers(n, timeout=timeout)


def test_the_setting_must_name_a_scheduler_address():
    assert Settings(dask_scheduler="tcp://10.0.0.5:8786").dask_scheduler == "tcp://10.0.0.5:8786"
    assert Settings(dask_scheduler=" ").dask_scheduler is None
    with pytest.raises(ValueError, match="dask_scheduler"):
        Settings(dask_scheduler="10.0.0.5:8786")


@pytest.mark.slow
def test_fifty_runs_finish_once_each_when_a_worker_is_killed_during_them(service, client):
    # kill -9 a worker process while it computes a run, once a few runs have been stored. The runs are posted
    # between the polls: the cluster computes a run about as fast as one is posted, so after all 50 were posted
    # there may be none left to see computing.
    ids: list[int] = []
    deadline = time.monotonic() + 120
    victim, seen = None, []
    with httpx.Client(base_url=f"{service.url}/api", headers=CLIENT_HEADERS) as api:  # one client, one TLS context
        while victim is None and time.monotonic() < deadline:
            if len(ids) < 50:
                posted = api.post("/runs", json={"spec": _point(len(ids))})
                assert posted.status_code == 202, posted.text
                ids.append(posted.json()["id"])
            done = api.get("/runs", params={"status": "done", "limit": 1}).json()["count"]
            busy = {addr: keys for addr, keys in client.processing().items() if keys}
            seen.append((round(time.monotonic() - deadline + 120, 1), done, sum(map(len, busy.values()))))
            if done >= 5 and busy:
                address, keys = next(iter(busy.items()))
                victim = int(str(keys[0]).split("-")[2])  # ilcrc-run-<run id>-<nonce>
                killed = _worker_pids(client)[address]
                os.kill(killed, signal.SIGKILL)
            if len(ids) == 50:
                time.sleep(0.05)
    if victim is None:
        failed = httpx.get(f"{service.url}/api/runs", params={"status": "failed", "limit": 3}).json()
        raise AssertionError(
            f"no worker was seen computing a run; (s, runs done, tasks processing): {seen[::10]}; failed runs: "
            f"{failed['count']}, {[(run['id'], run['error']) for run in failed['data']]}"
        )

    ids += [_submit(service.url, _point(i)) for i in range(len(ids), 50)]
    runs = [wait_status(service.url, run_id, ENDED, timeout=180) for run_id in ids]
    # Dask runs a killed worker's task again elsewhere (it would fail it, with the reason, after 3 deaths)
    not_done = [(run["id"], run["status"], run["error"]) for run in runs if run["status"] != "done"]
    assert not not_done, not_done
    with sqlite3.connect(service.db_path) as db:
        assert db.execute("SELECT COUNT(*) FROM runs WHERE status IN ('queued', 'running')").fetchone() == (0,)
        stored = dict(db.execute("SELECT run_id, COUNT(*) FROM trials GROUP BY run_id").fetchall())
    assert all(stored[run["id"]] == POINT["trials"] for run in runs), "one result stored per run"
    assert events(service.url, victim) == [("done", {"status": "done"})]
    _wait_workers(client, 2)
    assert killed not in _worker_pids(client).values(), "the nanny replaced the killed process"


def test_a_run_gives_the_local_pools_numbers_to_the_bit(service, tmp_path):
    specs = [
        _point(3),
        {"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "trials": 12, "noise": {"std": 1e-5}},
    ]
    dask_ids = [_submit(service.url, spec) for spec in specs]
    with live_service(tmp_path, workers=1) as local:  # one worker process to start: the two runs are short
        local_ids = [_submit(local.url, spec) for spec in specs]
        for ids, url in ((dask_ids, service.url), (local_ids, local.url)):
            assert [wait_status(url, run_id, ENDED)["status"] for run_id in ids] == ["done", "done"]
        for here, there in zip(dask_ids, local_ids, strict=True):
            for path in ("metrics", "trials/1", "trials/12"):
                ours = httpx.get(f"{service.url}/api/runs/{here}/{path}", timeout=30).json()
                theirs = httpx.get(f"{local.url}/api/runs/{there}/{path}", timeout=30).json()
                assert ours == theirs, path  # JSON floats round-trip exactly: equal means the same bits
            assert (
                httpx.get(f"{service.url}/api/runs/{here}").json()["summary"]
                == (httpx.get(f"{local.url}/api/runs/{there}").json()["summary"])
            )


def test_every_trial_is_reported_live_with_its_mse_then_done(service):
    assert_reported_live(service.url)


def test_cancel_a_queued_and_a_running_run(service, client):
    _wait_workers(client, 2)
    running = [_submit(service.url, LONG_SPEC) for _ in range(2)]
    for run_id in running:
        wait_status(service.url, run_id, {"running"}, timeout=60)
    queued = _submit(service.url, LONG_SPEC)
    answer = httpx.post(f"{service.url}/api/runs/{queued}/cancel", headers=CLIENT_HEADERS, timeout=30)
    assert answer.status_code == 200 and answer.json()["status"] == "cancelled"
    assert events(service.url, queued) == [("cancelled", {"status": "cancelled"})]

    stopped_at = time.monotonic()
    for run_id in running:
        answer = httpx.post(f"{service.url}/api/runs/{run_id}/cancel", headers=CLIENT_HEADERS, timeout=30)
        assert answer.status_code == 200 and answer.json()["status"] == "cancelled"
    # both workers are free again: the next run starts and finishes while the cancelled ones would still run
    quick = _submit(service.url, {**DEFAULT_SPEC, "trials": 3, "axes": {"z": {}}})
    assert wait_status(service.url, quick, ENDED, timeout=60)["status"] == "done"
    assert time.monotonic() - stopped_at < 30
    # the scheduler hears of the cancelled tasks' end a moment later, under load up to a few seconds
    until(lambda: not any(client.processing().values()), timeout_s=15)  # no cancelled run is still computing
    for run_id in [*running, queued]:
        assert httpx.get(f"{service.url}/api/runs/{run_id}/metrics").json()["trials_done"] == 0


@pytest.mark.slow
def test_a_run_that_does_not_stop_in_time_is_cancelled_and_its_worker_restarted(service, client):
    _wait_workers(client, 2)
    slow = _submit(service.url, LONG_DESIGN_SPEC)
    wait_status(service.url, slow, {"running"}, timeout=60)
    (address,) = [addr for addr, keys in client.processing().items() if any(f"-{slow}-" in str(k) for k in keys)]
    designing = _worker_pids(client)[address]
    answer = httpx.post(f"{service.url}/api/runs/{slow}/cancel", headers=CLIENT_HEADERS, timeout=30)
    assert answer.status_code == 200 and answer.json()["status"] == "cancelled"
    deadline = time.monotonic() + 90
    while _alive(designing):
        assert time.monotonic() < deadline, "the worker still designing the cancelled run was not restarted"
        time.sleep(0.2)
    _wait_workers(client, 2)
    quick = _submit(service.url, {**DEFAULT_SPEC, "trials": 3, "axes": {"z": {}}})
    assert wait_status(service.url, quick, ENDED, timeout=60)["status"] == "done"
    assert httpx.get(f"{service.url}/api/runs/{slow}").json()["status"] == "cancelled"


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def test_an_unreachable_scheduler_stops_the_service_with_the_reason(tmp_path: Path):
    from tests.support.live_server import free_port, start_service

    address = f"tcp://127.0.0.1:{free_port()}"
    with pytest.raises(RuntimeError) as failed:
        start_service(
            tmp_path, env={"ILCRC_DASK_SCHEDULER": address, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}
        )
    assert f"cannot reach the Dask scheduler {address} (ILCRC_DASK_SCHEDULER)" in str(failed.value)
