"""Tunings through a real `ilcrc serve` (two worker processes) and a real database: a few evaluations finish
with the engine's numbers, a cancel stops the tuning, and a restarted service goes on with it from its
database alone (no Optuna storage beside it: what the service wrote is what `service/stores.py` names)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import httpx
import pytest

from ilcrc.engine import run
from ilcrc.service.settings import Settings
from ilcrc.service.stores import stores
from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service

# tunings, their runs and Optuna studies stored
# slow, left out of --quick: a live service restarted mid-tuning
pytestmark = [pytest.mark.store, pytest.mark.slow]

GANTRY_20 = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 20}
SPACE = {"weights.q1": {"log": [0.1, 1000]}, "weights.q2": {"log": [0.01, 1]}}


def _wait(api: httpx.Client, tuning_id: int, check, timeout_s: float = 300.0) -> dict:
    deadline = time.monotonic() + timeout_s
    while True:
        tuning = api.get(f"/tunings/{tuning_id}").json()
        if check(tuning):
            return tuning
        if time.monotonic() > deadline:
            raise AssertionError(
                f"tuning {tuning_id} still {tuning['status']} ({tuning['progress']}) after {timeout_s} s"
            )
        time.sleep(0.2)


def _post(api: httpx.Client, body: dict) -> dict:
    created = api.post("/tunings", json=body)
    assert created.status_code == 202, created.text
    return created.json()


def test_a_four_evaluation_tuning_finishes_with_the_engines_numbers(api: httpx.Client, service: LiveService):
    tuning = _post(api, {"spec": GANTRY_20, "space": SPACE, "evaluations": 4, "startup": 2, "seed": 3})
    assert tuning["parallel"] == 2
    view = _wait(api, tuning["id"], lambda t: t["status"] == "done")
    assert view["progress"] == {"done": 4, "total": 4}
    for evaluation in view["evaluations"]:
        weights = {"q1": evaluation["params"]["weights.q1"], "q2": evaluation["params"]["weights.q2"], "r": 1.0}
        expected = float(run({**GANTRY_20, "weights": weights}).mse[-1])
        assert evaluation["state"] == "complete" and evaluation["final_mse"] == expected
        assert evaluation["value"] == pytest.approx(math.log10(expected))
    assert view["best"]["value"] == min(view["best_so_far"]) == min(e["value"] for e in view["evaluations"])
    assert not (service.db_path.parent / "ilcrc.optuna.db").exists()


def test_cancel_stops_a_live_tuning(api: httpx.Client):
    tuning = _post(api, {"spec": {**GANTRY_20, "trials": 200}, "space": SPACE, "evaluations": 40})
    _wait(api, tuning["id"], lambda t: t["evaluations"], timeout_s=60)
    cancelled = api.post(f"/tunings/{tuning['id']}/cancel")
    assert cancelled.status_code == 200 and cancelled.json()["status"] == "cancelled"
    asked = len(api.get(f"/tunings/{tuning['id']}").json()["evaluations"])

    def runs_ended(view: dict) -> bool:
        """Every run asked for has ended: the tuner heard of each end, when it would ask for the next one."""
        ids = [run_id for evaluation in view["evaluations"] for run_id in evaluation["run_ids"]]
        return all(api.get(f"/runs/{i}").json()["status"] in ("done", "failed", "cancelled") for i in ids)

    view = _wait(api, tuning["id"], runs_ended, timeout_s=60)
    assert len(view["evaluations"]) == asked < 40
    for evaluation in view["evaluations"]:
        assert evaluation["state"] in ("complete", "fail")
        for run_id in evaluation["run_ids"]:
            assert api.get(f"/runs/{run_id}").json()["status"] in ("done", "cancelled")


@pytest.mark.sqlite_file  # restarts on the same SQLite file
def test_a_restarted_service_goes_on_with_its_tuning(tmp_path: Path):
    db_path = tmp_path / "ilcrc.db"
    body = {"spec": {**GANTRY_20, "trials": 100}, "space": SPACE, "evaluations": 6, "startup": 3}
    with (
        live_service(tmp_path / "first", db_path=db_path) as svc,
        httpx.Client(base_url=f"{svc.url}/api", timeout=30, headers=CLIENT_HEADERS) as api,
    ):
        tuning = _post(api, body)
        _wait(api, tuning["id"], lambda t: t["progress"]["done"] >= 2)
    with (
        live_service(tmp_path / "second", db_path=db_path) as svc,
        httpx.Client(base_url=f"{svc.url}/api", timeout=30, headers=CLIENT_HEADERS) as api,
    ):
        view = _wait(api, tuning["id"], lambda t: t["status"] == "done")
    assert view["progress"] == {"done": 6, "total": 6}
    states = [e["state"] for e in view["evaluations"]]
    assert states.count("complete") >= 4 and set(states) <= {"complete", "fail"}
    for evaluation in view["evaluations"]:  # a run the first service's stop interrupted was queued again
        assert "interrupted" not in (evaluation.get("error") or ""), evaluation
    assert len({str(e["params"]) for e in view["evaluations"]}) == 6  # none drawn twice
    written = {path.resolve() for path in tmp_path.iterdir()} - {(tmp_path / d).resolve() for d in ("first", "second")}
    named = {path.resolve() for store in stores(Settings.for_sqlite_file(db_path)) for path in store.paths}
    assert db_path.resolve() in written and written <= named, (written, named)  # every store is named, for a backup
