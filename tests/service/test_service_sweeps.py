"""Sweeps through a real `ilcrc serve` (two worker processes) and a real database: every point runs as a
normal run, is scored from what the store holds, a design that fails is recorded with its reason, and a
cancel stops the queued points."""

from __future__ import annotations

import time

import httpx
import numpy as np
import pytest

from ilcrc.engine import run
from ilcrc.service.studies.driver import SLOTS_PER_WORKER
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # sweeps and their runs stored

GANTRY_20 = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 20}
SLOTS = SLOTS_PER_WORKER * 2  # the shared service has two workers: a sweep's runs queued or running at a time


def _wait_sweep(api: httpx.Client, sweep_id: int, statuses: set[str], timeout_s: float = 120.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while True:
        sweep = api.get(f"/sweeps/{sweep_id}").json()
        if sweep["status"] in statuses:
            return sweep
        if time.monotonic() > deadline:
            raise AssertionError(f"sweep {sweep_id} still {sweep['status']} ({sweep['progress']}) after {timeout_s} s")
        time.sleep(0.1)


def _wait_points(api: httpx.Client, sweep_id: int, check, timeout_s: float = 120.0) -> dict:
    """The sweep once `check(point)` holds for each of its points."""
    deadline = time.monotonic() + timeout_s
    while True:
        sweep = api.get(f"/sweeps/{sweep_id}").json()
        if all(check(point) for point in sweep["points"]):
            return sweep
        assert time.monotonic() < deadline, f"sweep {sweep_id}: {[p['status'] for p in sweep['points']]}"
        time.sleep(0.1)


def test_a_six_point_sweep_finishes_with_every_metric_and_its_failed_designs_recorded(api: httpx.Client):
    body = {
        "spec": GANTRY_20,
        "grid": {"weights.q1": [0.1, 10.0, 1e300], "weights.r": [1.0, 10.0]},  # q1 = 1e300: no Riccati solution
        "name": "live q1 x r",
    }
    created = api.post("/sweeps", json=body)
    assert created.status_code == 202, created.text
    sweep = _wait_sweep(api, created.json()["id"], {"done"})
    assert sweep["progress"] == {"done": 6, "total": 6, "runs": 6}
    good, failed = sweep["points"][:4], sweep["points"][4:]
    for point in good:
        assert point["status"] == "done" and point["error"] is None
        assert point["final_mse"] > 0 and point["mean_effort"] > 0 and point["stable"] is True
        assert point["diverged"] is False and 0.99 < point["slowest_mode"] < 1.0
        expected = run(
            {
                **GANTRY_20,
                "weights": {"q1": point["params"]["weights.q1"], "q2": 0.01, "r": point["params"]["weights.r"]},
            }
        )
        assert point["final_mse"] == float(expected.mse[-1])
        reached = np.flatnonzero(expected.mse <= 1e-3 * expected.mse[0])
        assert point["trials_to_target"] == (int(reached[0]) + 1 if reached.size else None)
    for point in failed:
        assert point["status"] == "failed" and point["final_mse"] is None
        assert "cannot be designed" in point["error"] and "Riccati" in point["error"]
        assert api.get(f"/runs/{point['run_id']}").json()["error"] == point["error"]
    best = min(good, key=lambda p: p["final_mse"])
    assert sweep["best"]["index"] == best["index"]


def test_cancelling_a_sweep_cancels_its_queued_points(api: httpx.Client, service: LiveService):
    body = {"spec": {**GANTRY_20, "trials": 200}, "grid": {"weights.q1": {"log": [0.1, 1000], "points": 40}}}
    created = api.post("/sweeps", json=body).json()
    deadline = time.monotonic() + 60
    while api.get(f"/sweeps/{created['id']}").json()["progress"]["done"] < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    cancelled = api.post(f"/sweeps/{created['id']}/cancel")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    # the points that were running end as the workers report them
    sweep = _wait_points(api, created["id"], lambda point: point["status"] in ("done", "cancelled"))
    statuses = [p["status"] for p in sweep["points"]]
    assert "done" in statuses and statuses.count("cancelled") >= 40 - SLOTS
    assert set(statuses) <= {"done", "cancelled"}
    runs = api.get("/runs", params={"tag": f"sweep-{created['id']}", "limit": 100}).json()
    assert runs["count"] <= SLOTS + statuses.count("done")  # the unfed points never became runs
    assert sweep["progress"]["done"] == runs["count"] < 40  # the points that ran, not those never fed
    assert {r["status"] for r in runs["data"]} <= {"done", "cancelled"}
    assert api.post(f"/sweeps/{created['id']}/cancel").status_code == 409
