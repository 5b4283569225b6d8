"""Sweeps in process: `TestClient(create_app(...))` on a real SQLite file and a real PostgreSQL database,
with the scripted executor standing in for the workers, so that the test decides when each point runs,
fails or ends (`studies.driver`, `routes/sweeps.py`)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from ilcrc.service.jobs import JobStarted
from ilcrc.service.studies.driver import SLOTS_PER_WORKER, study_tag
from tests.service import test_api_logic as in_process
from tests.support.scripted_executor import ScriptedExecutor
from tests.support.studies import finish_study, submit, until

pytestmark = [pytest.mark.store, pytest.mark.sqlite_file]  # runs on both databases by itself

BASE = {"scheme": {"mode": "ilc", "models": 1, "error_path": "current"}, "trials": 3, "axes": {"x": {}}}
SWEEP = {
    "spec": BASE,
    "grid": {"weights.q1": {"log": [0.1, 10], "points": 3}, "weights.r": [1, 10]},
    "conditions": [{}, {"true_plant": {"gain": 1.3}}],
    "name": "q1 x r",
    "tags": ["study"],
}
EVIL = {"Origin": "http://evil.example"}
SLOTS = SLOTS_PER_WORKER * 1  # the in-process app has one worker: the sweep's runs queued or running at a time

client = in_process.client  # the fixtures: an app on a fresh SQLite file and on a fresh PostgreSQL database
executor = in_process.executor
_client = in_process._client


def _sweep(client, body=SWEEP) -> dict:
    return submit(client, "/api/sweeps", body)


def sweep_tag(sweep_id: int) -> str:
    return study_tag("sweep", sweep_id)


def test_a_sweep_runs_every_point_under_every_condition_and_scores_its_worst_case(client, executor):
    sweep = _sweep(client)
    assert sweep["progress"] == {"done": 0, "total": 6, "runs": 12}
    assert sweep["fields"] == ["weights.q1", "weights.r"] and sweep["status"] == "running"
    until(lambda: len(executor.submitted) == SLOTS)
    nominal_spec = dict(executor.submitted)[executor.submitted[0][0]]
    assert nominal_spec["weights"] == {"q1": 0.1, "q2": 0.01, "r": 1}  # the variant's q2, the point's q1 and r
    assert dict(executor.submitted)[executor.submitted[1][0]]["true_plant"] == {"gain": 1.3}
    view = finish_study(client, executor, f"/api/sweeps/{sweep['id']}")
    assert view["status"] == "done" and len(executor.submitted) == 12
    assert view["progress"] == {"done": 6, "total": 6, "runs": 12}
    for point in view["points"]:
        assert point["status"] == "done" and len(point["runs"]) == 2
        nominal, lab = point["runs"]
        assert point["final_mse"] == max(nominal["final_mse"], lab["final_mse"])
        assert point["mean_effort"] == max(nominal["mean_effort"], lab["mean_effort"])
        assert point["stable"] is True and point["slowest_mode"] > 0.9
        run = client.get(f"/api/runs/{nominal['run_id']}").json()
        assert run["summary"]["final_mse"] == nominal["final_mse"]
        assert sweep_tag(sweep["id"]) in run["tags"] and "study" in run["tags"]
    finals = [p["final_mse"] for p in view["points"]]
    assert view["best"]["index"] == finals.index(min(finals))
    tagged = client.get("/api/runs", params={"tag": sweep_tag(sweep["id"])}).json()
    assert tagged["count"] == 12


def test_trials_to_target_and_a_budget_choose_the_best_point(client, executor):
    body = {**SWEEP, "conditions": [], "target": 0.5, "budget": {"mean_effort": 0.2}}
    sweep = _sweep(client, body)
    view = finish_study(client, executor, f"/api/sweeps/{sweep['id']}")
    for point in view["points"]:
        mse = client.get(f"/api/runs/{point['run_id']}/metrics").json()["mse"]
        expected = next((k for k, m in enumerate(mse, 1) if m <= 0.5 * mse[0]), None)
        assert point["trials_to_target"] == expected
    within = [p for p in view["points"] if p["mean_effort"] <= 0.2]
    assert within, "the budget should leave some point"
    assert view["best"]["final_mse"] == min(p["final_mse"] for p in within)


def test_a_failing_design_point_is_recorded_failed_with_its_reason_and_never_chosen(client, executor):
    sweep = _sweep(client, {**SWEEP, "conditions": []})
    reason = "weights.q1: has 2 entries; this design needs 1 or 200"
    view = finish_study(client, executor, f"/api/sweeps/{sweep['id']}", fail={0: reason})
    failed = view["points"][0]
    assert failed["status"] == "failed" and failed["final_mse"] is None
    assert failed["error"] == "weights.q1: has 2 entries; this design needs 1 or 200"
    assert view["best"]["index"] != 0 and view["progress"]["done"] == 6


def test_a_large_sweep_waits_for_room_instead_of_being_refused(tmp_path: Path, executor):
    body = {**SWEEP, "grid": {"weights.q1": {"log": [0.1, 10], "points": 12}}, "conditions": []}
    with _client(tmp_path / "a.db", executor, max_active_runs=3) as c:  # a reserve of 1 for single runs
        other = c.post("/api/runs", json={"spec": BASE})
        assert other.status_code == 202
        sweep = _sweep(c, body)
        until(lambda: len(executor.submitted) == 2)  # 3 - 1 kept for single runs - 1 taken: one of the 12
        time.sleep(0.2)
        assert len(executor.submitted) == 2
        assert c.post("/api/runs", json={"spec": BASE}).status_code == 202  # the reserve
        assert c.post("/api/runs", json={"spec": BASE}).status_code == 429
        view = finish_study(c, executor, f"/api/sweeps/{sweep['id']}")
        assert [p["status"] for p in view["points"]] == ["done"] * 12


def test_cancel_cancels_the_queued_points_and_the_ones_not_yet_fed(client, executor):
    body = {**SWEEP, "grid": {"weights.q1": {"log": [0.1, 10], "points": 20}}, "conditions": []}
    sweep = _sweep(client, body)
    until(lambda: len(executor.submitted) == SLOTS)
    first, second = executor.submitted[0][0], executor.submitted[1][0]
    executor.report(JobStarted(first))
    executor.finish(first)
    executor.report(JobStarted(second))
    until(lambda: client.get(f"/api/runs/{second}").json()["status"] == "running")
    until(lambda: len(executor.submitted) == SLOTS + 1)  # the finished point's slot refilled
    response = client.post(f"/api/sweeps/{sweep['id']}/cancel")
    assert response.status_code == 200 and response.json()["status"] == "cancelled"
    view = client.get(f"/api/sweeps/{sweep['id']}").json()
    statuses = [p["status"] for p in view["points"]]
    assert statuses[0] == "done" and statuses[1:] == ["cancelled"] * 19
    assert view["progress"] == {"done": 1 + SLOTS, "total": 20, "runs": 20}  # the points fed: not the 19 never run
    submitted = [run_id for run_id, _ in executor.submitted]
    assert set(executor.cancelled) == set(submitted[1:])  # the running one and every queued one
    assert client.post(f"/api/sweeps/{sweep['id']}/cancel").status_code == 409
    time.sleep(0.2)
    assert len(executor.submitted) == SLOTS + 1  # nothing fed after the cancel


def test_delete_removes_the_sweep_with_its_runs_or_keeps_them(client, executor):
    kept, gone = _sweep(client, {**SWEEP, "conditions": []}), _sweep(client, {**SWEEP, "conditions": []})
    for sweep in (kept, gone):
        assert finish_study(client, executor, f"/api/sweeps/{sweep['id']}")["status"] == "done"
    assert client.delete(f"/api/sweeps/{kept['id']}", params={"keep_runs": True}).status_code == 204
    assert client.delete(f"/api/sweeps/{gone['id']}").status_code == 204
    assert client.get(f"/api/sweeps/{gone['id']}").status_code == 404
    assert client.get("/api/runs", params={"tag": sweep_tag(kept["id"])}).json()["count"] == 6
    assert client.get("/api/runs", params={"tag": sweep_tag(gone["id"])}).json()["count"] == 0
    # the runs kept outlive the sweep that made them: single runs from then on
    assert client.get("/api/runs", params={"origin": "single"}).json()["count"] == 6
    assert client.get("/api/runs", params={"origin": "sweep"}).json()["count"] == 0
    assert client.get("/api/sweeps").json()["count"] == 0


def test_a_deleted_run_shows_as_a_deleted_point(client, executor):
    sweep = _sweep(client, {**SWEEP, "conditions": []})
    finish_study(client, executor, f"/api/sweeps/{sweep['id']}")
    assert client.delete(f"/api/runs/{executor.submitted[2][0]}").status_code == 204
    point = client.get(f"/api/sweeps/{sweep['id']}").json()["points"][2]
    assert point["status"] == "deleted" and point["run_id"] is None


def test_a_restarted_service_goes_on_feeding_its_sweeps(tmp_path: Path):
    body = {**SWEEP, "grid": {"weights.q1": {"log": [0.1, 10], "points": SLOTS + 4}}, "conditions": []}
    first = ScriptedExecutor()
    with _client(tmp_path / "a.db", first) as c:
        sweep = _sweep(c, body)
        until(lambda: len(first.submitted) == SLOTS)
    again = ScriptedExecutor()
    with _client(tmp_path / "a.db", again) as c:
        until(lambda: len(again.submitted) == SLOTS)  # the queued ones again, then no more until room
        assert [run_id for run_id, _ in again.submitted] == [run_id for run_id, _ in first.submitted]
        view = finish_study(c, again, f"/api/sweeps/{sweep['id']}")
        assert view["progress"]["done"] == SLOTS + 4


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"grid": {"weights.q9": [1.0]}}, ["body", "grid", "weights.q9"], "Extra inputs"),
        ({"grid": {"weights.q1": {"linear": [-1, 1], "points": 3}}}, ["body", "grid", "weights.q1"], "greater than 0"),
        ({"grid": {"trials.x": [1]}}, ["body", "grid", "trials.x"], "not an object"),
        ({"max_points": 11}, ["body", "grid"], "12 runs, more than max_points = 11"),
        ({"max_points": 5000}, ["body", "max_points"], "less than or equal to 1000"),
        ({"conditions": [{}, {"noise": {"std": -1}}]}, ["body", "conditions", 1, "noise", "std"], "greater than"),
        ({"spec": {"scheme": {"mode": "rc", "models": 1, "error_path": "previous"}}}, ["body", "spec"], ""),
        ({"budget": {"peak": 1.0}}, ["body", "budget", "peak", "[key]"], ""),
        ({"budget": {"mean_effort": -1}}, ["body", "budget", "mean_effort"], "never below 0 (a mean of u^2)"),
        ({"budget": {"trials_to_target": 0.5}}, ["body", "budget", "trials_to_target"], "never below 1"),
    ],
)
def test_a_bad_sweep_is_a_422_naming_its_field(client, executor, change, loc, words):
    response = client.post("/api/sweeps", json={**SWEEP, **change})
    assert response.status_code == 422, response.text
    matching = [e for e in response.json()["detail"] if e["loc"][: len(loc)] == loc]
    assert matching, response.text
    assert words in matching[0]["msg"]
    assert client.get("/api/sweeps").json()["count"] == 0 and executor.submitted == []


def test_a_cross_origin_sweep_is_refused_before_it_is_stored(client, executor):
    response = client.post("/api/sweeps", json=SWEEP, headers=EVIL)
    assert response.status_code == 403
    assert client.get("/api/sweeps").json()["count"] == 0


def test_a_random_sweep_draws_its_seeded_points_inside_the_ranges(client, executor):
    body = {
        **SWEEP,
        "sampling": "random",
        "seed": 7,
        "max_points": 10,
        "grid": {"weights.q1": {"log": [0.1, 1000], "points": 2}, "true_plant.gain": [1.0, 1.3]},
    }
    first, again = _sweep(client, body), _sweep(client, body)
    assert first["progress"] == {"done": 0, "total": 5, "runs": 10}  # 10 runs over two conditions
    params = [p["params"] for p in client.get(f"/api/sweeps/{first['id']}").json()["points"]]
    assert params == [p["params"] for p in client.get(f"/api/sweeps/{again['id']}").json()["points"]]
    assert all(0.1 <= p["weights.q1"] <= 1000 and p["true_plant.gain"] in (1.0, 1.3) for p in params)
    nominal_run, lab_run = finish_study(client, executor, f"/api/sweeps/{first['id']}")["points"][0]["runs"]
    specs = dict(executor.submitted)
    nominal = specs[nominal_run["run_id"]]
    assert nominal["weights"]["q1"] == params[0]["weights.q1"]
    assert nominal["true_plant"] == {"gain": params[0]["true_plant.gain"]}
    assert specs[lab_run["run_id"]]["true_plant"] == {"gain": 1.3}  # the condition wins over the point
