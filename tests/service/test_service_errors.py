"""Every bad input gets its status code and a message that names the field (docs/api.md)."""

from __future__ import annotations

import httpx
import pytest

from ilcrc.engine import LIMITS
from tests.support.api import DEFAULT_SPEC, events, wait_status
from tests.support.live_server import LiveService

SCHEME = DEFAULT_SPEC["scheme"]


def _spec(**fields):
    return {"scheme": SCHEME, **fields}


@pytest.mark.parametrize(
    ("body", "loc", "says"),
    [
        ({"spec": _spec(colour="red")}, ["body", "spec", "colour"], "Extra inputs are not permitted"),
        ({"spec": _spec(trials="many")}, ["body", "spec", "trials"], "valid integer"),
        (
            {"spec": {"scheme": {"mode": "rc", "models": 1, "error_path": "previous"}}},
            ["body", "spec", "scheme"],
            "error_path must be 'current'",
        ),
        (
            {"spec": _spec(weights={"q1": -1.0, "q2": 1.0, "r": 1.0})},
            ["body", "spec", "weights", "q1"],
            "greater than 0",
        ),
        ({"spec": _spec(trials=LIMITS["trials"] + 1)}, ["body", "spec", "trials"], f"{LIMITS['trials']}"),
        ({"spec": _spec(), "owner": "me"}, ["body", "owner"], "Extra inputs are not permitted"),
        ({"name": "no spec"}, ["body", "spec"], "Field required"),
        (
            {"spec": _spec(samples=200, reference=[0.0] * 150)},
            ["body", "spec", "reference"],
            "150 samples long but samples = 200",
        ),
        (
            {"spec": _spec(axes={"y": {"disturbance": {"samples": [0.1] * 7}}})},
            ["body", "spec", "axes", "y", "disturbance", "samples"],
            "expected N = 200",
        ),
        (
            {"spec": _spec(samples=2000, weights={"q1": [1.0, 2.0], "q2": 1.0, "r": 1.0})},
            ["body", "spec", "weights", "q1"],
            "has 2 entries; this design needs 1 or 2000",
        ),
        (
            {"spec": _spec(axes={"z": {"observer": {"ro": [1.0, 1.0]}}})},
            ["body", "spec", "axes", "z", "observer", "ro"],
            "needs 1 or 1",
        ),
        (
            {
                "spec": _spec(
                    plant={"dt": 0.01, "a": [[0.5]], "b": [[1.0, 0.5]], "c": [[1.0]], "d": [[0.0, 0.0]]},
                    reference=[0.0] * 20,
                )
            },
            ["body", "spec", "plant"],
            "ILC needs p = m",
        ),
    ],
    ids=[
        "unknown-field",
        "wrong-type",
        "rc-1-previous",
        "negative-weight",
        "trials-beyond-limit",
        "unknown-body-field",
        "missing-spec",
        "reference-not-N-long",
        "disturbance-not-N-long",
        "weight-list-length",
        "axis-observer-list-length",
        "ilc-with-p-above-m",
    ],
)
def test_bad_submission_is_422_naming_the_field(api, body, loc, says):
    response = api.post("/runs", json=body)
    assert response.status_code == 422, response.text
    errors = response.json()["detail"]
    matching = [e for e in errors if e["loc"][: len(loc)] == loc]
    assert matching, errors
    assert any(says in e["msg"] for e in matching), matching


@pytest.mark.store
def test_nothing_is_stored_for_a_rejected_spec(api):
    before = api.get("/runs").json()["count"]
    api.post("/runs", json={"spec": _spec(colour="red")})
    assert api.get("/runs").json()["count"] == before


@pytest.mark.store
@pytest.mark.parametrize(
    "path", ["/runs/9999", "/runs/9999/metrics", "/runs/9999/trials/1", "/runs/9999/events", "/runs/9999/export"]
)
def test_unknown_run_is_404(api, path):
    response = api.get(path)
    assert response.status_code == 404
    assert response.json() == {"detail": "run 9999 not found"}


@pytest.mark.store
@pytest.mark.parametrize(
    ("method", "path"),
    [("POST", "/runs/9999/cancel"), ("DELETE", "/runs/9999"), ("PATCH", "/runs/9999"), ("POST", "/runs/9999/clone")],
)
def test_unknown_run_is_404_for_changes_too(api, method, path):
    response = api.request(method, path, json={} if method != "DELETE" else None)
    assert response.status_code == 404 and response.json()["detail"] == "run 9999 not found"


@pytest.mark.store
def test_cancel_of_a_finished_run_is_409_and_its_events_end_at_once(api, service: LiveService):
    run_id = api.post("/runs", json={"spec": _spec(trials=3, axes={"z": {}})}).json()["id"]
    wait_status(service.url, run_id, {"done"})
    response = api.post(f"/runs/{run_id}/cancel")
    assert response.status_code == 409
    assert response.json()["detail"] == f"run {run_id} has already finished (done)"
    stream = api.get(f"/runs/{run_id}/events")
    assert stream.headers["content-type"].startswith("text/event-stream")
    assert stream.text == 'event: done\ndata: {"status": "done"}\n\n'


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"sort": "colour"}, "sort"),
        ({"status": "sleeping"}, "status"),
        ({"limit": 0}, "limit"),
        ({"models": 3}, "models"),
        ({"mode": "pid"}, "mode"),
    ],
)
def test_bad_list_query_is_422(api, params, field):
    response = api.get("/runs", params=params)
    assert response.status_code == 422 and response.json()["detail"][0]["loc"] == ["query", field]


@pytest.mark.store
def test_bad_patch_and_export_format_are_422(api, service: LiveService):
    run_id = api.post("/runs", json={"spec": _spec(trials=2, axes={"y": {}})}).json()["id"]
    assert api.patch(f"/runs/{run_id}", json={"tags": "one"}).json()["detail"][0]["loc"] == ["body", "tags"]
    assert api.patch(f"/runs/{run_id}", json={"status": "done"}).status_code == 422
    assert api.get(f"/runs/{run_id}/export", params={"format": "xlsx"}).status_code == 422
    bad_clone = api.post(f"/runs/{run_id}/clone", json={"overrides": {"trials": 0}})
    assert bad_clone.status_code == 422 and bad_clone.json()["detail"][0]["loc"] == ["body", "spec", "trials"]


def test_request_body_over_the_limit_is_413(api):
    limit = api.get("/schemes").json()["server_limits"]["max_request_bytes"]
    padding = "x" * limit
    response = api.post("/runs", json={"spec": _spec(), "notes": padding})
    assert response.status_code == 413
    assert response.json() == {"detail": f"request body larger than {limit} bytes"}


def test_schemes_carry_engine_and_server_limits(api):
    body = api.get("/schemes").json()
    assert body["limits"] == LIMITS
    assert set(body["server_limits"]) >= {"max_request_bytes", "max_active_runs", "max_page_size", "workers"}
    assert len(body["variants"]) == 7


def test_invalid_json_is_422(service: LiveService):
    response = httpx.post(f"{service.url}/api/runs", content=b"{not json", headers={"content-type": "application/json"})
    assert response.status_code == 422


# B = 0: not stabilisable, so the design is impossible (found only when the run designs, not at submission)
UNDESIGNABLE_PLANT = {"dt": 0.01, "a": [[0.5]], "b": [[0.0]], "c": [[1.0]], "d": [[0.0]]}


@pytest.mark.store
def test_an_engine_failure_fails_only_that_run(api, service: LiveService):
    failing = api.post("/runs", json={"spec": _spec(trials=2, axes={"x": {"plant": UNDESIGNABLE_PLANT}})}).json()
    fine = api.post("/runs", json={"spec": _spec(trials=2, axes={"z": {}})}).json()
    stream = events(service.url, failing["id"])
    run = api.get(f"/runs/{failing['id']}").json()
    assert run["status"] == "failed" and "cannot be designed" in run["error"] and run["summary"] is None
    assert stream[-1] == ("failed", {"status": "failed", "error": run["error"]})
    assert wait_status(service.url, fine["id"], {"done", "failed"})["status"] == "done"


def test_designs_answer_the_analysis_or_the_design_error(api):
    report = api.post("/designs", json={"spec": _spec(axes={"x": {}})}, timeout=120)
    assert report.status_code == 200 and set(report.json()["axes"]) == {"x"}
    impossible = api.post("/designs", json={"spec": _spec(axes={"x": {"plant": UNDESIGNABLE_PLANT}})}, timeout=120)
    assert impossible.status_code == 422
    (error,) = impossible.json()["detail"]
    assert error["loc"] == ["body", "spec", "scheme"] and error["type"] == "DesignError"
    assert "cannot be designed" in error["msg"]
    assert api.post("/designs", json={"spec": _spec(trials=0)}).status_code == 422
