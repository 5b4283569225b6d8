"""Runs through a real `ilcrc serve` and a real SQLite file: results identical to the engine's own."""

from __future__ import annotations

import csv
import io
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import httpx
import numpy as np
import pytest

from ilcrc.engine import RunResult, design_axes, solutions
from tests.support.api import DEFAULT_SPEC, assert_reported_live, events, wait_status
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # runs stored, listed, changed, deleted


@pytest.fixture(scope="module")
def default_run(service: LiveService) -> tuple[dict, list]:
    """The gantry's default run submitted once, its SSE events followed to the end."""
    created = httpx.post(f"{service.url}/api/runs", json={"spec": DEFAULT_SPEC, "tags": ["paper", "default"]})
    assert created.status_code == 202, created.text
    return created.json(), events(service.url, created.json()["id"])


# The engine run directly, configured as the service's workers are (one BLAS thread): a threaded BLAS
# sums in another order and moves the last digit (measured: 0.001870526017420439 vs ...203284).
_DIRECT = (
    "import json, pickle, sys; from ilcrc.engine import run; "
    "pickle.dump(run(json.loads(sys.argv[1])), sys.stdout.buffer)"
)


def _run_directly(spec: dict) -> RunResult:
    env = os.environ | {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env.pop("ILCRC_SOLUTIONS", None)  # a cold design
    done = subprocess.run(
        [sys.executable, "-c", _DIRECT, json.dumps(spec)], env=env, capture_output=True, check=True, timeout=300
    )
    return pickle.loads(done.stdout)


@pytest.fixture(scope="module")
def direct() -> RunResult:
    return _run_directly(DEFAULT_SPEC)


def test_submit_answers_at_once_with_the_queued_run(default_run):
    run, _ = default_run
    assert run["status"] == "queued" and run["summary"] is None
    assert run["name"] == "ilc-2-current" and run["tags"] == ["paper", "default"]
    assert run["spec"] == DEFAULT_SPEC and run["progress"] == {"trial": 0, "trials": 200}


def test_the_default_runs_stream_ends_with_done(default_run):
    """(It may open after the run's last trial: tests/support/api.assert_reported_live follows a run live.)"""
    assert default_run[1][-1] == ("done", {"status": "done"})


def test_metrics_are_the_engines_to_the_digit(api, default_run, direct):
    run_id = default_run[0]["id"]
    metrics = api.get(f"/runs/{run_id}/metrics").json()
    assert metrics["trials_done"] == metrics["trials"] == 200
    for key in ("mse", "effort", "peak"):
        assert metrics[key] == getattr(direct, key).tolist()
    for name, axis in direct.axes.items():
        stored = metrics["axes"][name]
        assert stored["mse"] == axis.mse.tolist() and stored["peak"] == axis.peak.tolist()
        assert stored["mse_channels"] == axis.mse_channels.T.tolist()
    summary = api.get(f"/runs/{run_id}").json()["summary"]
    assert summary == {"saturated_fraction": None, **direct.summary()}  # null: no rig, so nothing saturated


def _equation_files(spec: dict, store: Path, monkeypatch: pytest.MonkeyPatch) -> set[str]:
    """The store's file names for the Riccati equations of spec's design (designed here, in a store of
    its own)."""
    monkeypatch.setenv(solutions.ENV, str(store))
    solutions.forget()
    design_axes(spec)
    solutions.forget()
    monkeypatch.delenv(solutions.ENV)
    return {path.name for path in store.glob("*.npz")}


def test_a_retune_reuses_the_stored_estimator_and_gives_a_cold_designs_digits(api, service, tmp_path, monkeypatch):
    """Runs share Riccati solutions through `solutions/` next to the database: a run that changes only
    q1 finds the estimator's solution there (its file is not written again) and its numbers are those of
    a cold design."""
    first = {**DEFAULT_SPEC, "samples": 60, "trials": 20, "axes": {"x": {}}}
    retuned = {**first, "weights": {"q1": 0.3, "q2": 0.01, "r": 1.0}}
    names_first = _equation_files(first, tmp_path / "a", monkeypatch)
    names_retuned = _equation_files(retuned, tmp_path / "b", monkeypatch)
    (estimator,) = names_first & names_retuned
    store = service.db_path.parent / "solutions"
    for spec, names in ((first, names_first), (retuned, names_retuned)):
        run_id = api.post("/runs", json={"spec": spec}).json()["id"]
        assert wait_status(service.url, run_id, {"done", "failed"})["status"] == "done"
        assert names <= {path.name for path in store.glob("*.npz")}
        if spec is first:
            written = (store / estimator).stat().st_mtime_ns
    assert (store / estimator).stat().st_mtime_ns == written
    assert api.get(f"/runs/{run_id}/metrics").json()["mse"] == _run_directly(retuned).mse.tolist()


def test_events_report_every_trial_with_its_mse_then_done(service):
    """The SSE progress of trial k, for every trial after the stream opened, carries the MSE of trial k."""
    assert_reported_live(service.url)


@pytest.mark.parametrize("k", [1, 137, 200])
def test_a_stored_trial_is_the_engines_trial(api, default_run, direct, k):
    body = api.get(f"/runs/{default_run[0]['id']}/trials/{k}").json()
    assert (body["trial"], body["trials"], body["dt"]) == (k, 200, direct.axes["x"].dt)
    for name, axis in direct.axes.items():
        for signal, values in axis.trial(k - 1).items():
            np.testing.assert_array_equal(np.array(body["axes"][name][signal]), values.T)


def test_trial_out_of_range_is_404(api, default_run):
    run_id = default_run[0]["id"]
    for k in (0, 201):
        response = api.get(f"/runs/{run_id}/trials/{k}")
        assert response.status_code == 404 and f"trial {k}" in response.json()["detail"]


def test_export_csv_and_json(api, default_run, direct):
    run_id = default_run[0]["id"]
    rows = list(csv.DictReader(io.StringIO(api.get(f"/runs/{run_id}/export", params={"format": "csv"}).text)))
    assert len(rows) == 200 and list(rows[0]) == ["trial", "mse", "effort", "peak", "mse_x", "mse_y", "mse_z"]
    assert [float(r["mse"]) for r in rows] == direct.mse.tolist()
    body = api.get(f"/runs/{run_id}/export", params={"format": "json"}).json()
    assert body["run"]["id"] == run_id and body["metrics"]["mse"] == direct.mse.tolist()


def test_patch_list_filter_sort_clone_and_delete(api, default_run):
    run_id = default_run[0]["id"]
    patched = api.patch(f"/runs/{run_id}", json={"name": "baseline", "notes": "seed model"}).json()
    assert (patched["name"], patched["notes"], patched["tags"]) == ("baseline", "seed model", ["paper", "default"])

    clone = api.post(
        f"/runs/{run_id}/clone",
        json={"overrides": {"trials": 5, "scheme": {"error_path": "previous"}}, "tags": ["clone"]},
    )
    assert clone.status_code == 202, clone.text
    clone_run = wait_status(api.base_url.scheme + "://" + api.base_url.netloc.decode(), clone.json()["id"], {"done"})
    assert clone_run["scheme"] == {"mode": "ilc", "models": 2, "error_path": "previous"}
    assert clone_run["spec"]["trials"] == 5 and clone_run["progress"] == {"trial": 5, "trials": 5}

    page = api.get("/runs", params={"tag": "paper"}).json()
    assert run_id in [r["id"] for r in page["data"]] and clone_run["id"] not in [r["id"] for r in page["data"]]
    previous = api.get("/runs", params={"error_path": "previous", "status": "done"}).json()["data"]
    assert clone_run["id"] in [r["id"] for r in previous] and run_id not in [r["id"] for r in previous]
    assert all(r["scheme"]["error_path"] == "previous" for r in previous)  # the module's other runs may match too
    by_mse = [
        r["final_mse"]
        for r in (x["summary"] for x in api.get("/runs", params={"sort": "final_mse", "status": "done"}).json()["data"])
    ]
    assert by_mse == sorted(by_mse)
    everything = api.get("/runs", params={"sort": "created_at"}).json()
    assert [r["created_at"] for r in everything["data"]] == sorted(r["created_at"] for r in everything["data"])
    page = api.get("/runs", params={"sort": "created_at", "limit": 1, "offset": 1}).json()
    assert page["count"] == everything["count"] >= 2 and page["data"] == everything["data"][1:2]

    assert api.delete(f"/runs/{clone_run['id']}").status_code == 204
    assert api.get(f"/runs/{clone_run['id']}").status_code == 404
    assert api.get(f"/runs/{clone_run['id']}/metrics").status_code == 404


def test_ten_runs_at_once_all_finish(service: LiveService):
    specs = [{**DEFAULT_SPEC, "trials": 20 + i, "axes": {"x": {}}} for i in range(10)]
    with httpx.Client(base_url=service.url, timeout=30) as client:
        ids = [client.post("/api/runs", json={"spec": s, "tags": ["ten"]}).json()["id"] for s in specs]
    finished = [wait_status(service.url, run_id, {"done", "failed", "cancelled"}) for run_id in ids]
    assert [r["status"] for r in finished] == ["done"] * 10
    assert [r["progress"]["trial"] for r in finished] == [20 + i for i in range(10)]


def test_health_and_dashboard(service: LiveService):
    health = httpx.get(f"{service.url}/api/health").json()
    assert health["status"] == "ok" and health["viewer"]["port"] == service.viewer_port
    assert httpx.get(f"{service.url}/docs").status_code == 200
    dashboard = httpx.get(f"{service.url}/")
    assert dashboard.status_code == 200 and dashboard.headers["content-type"].startswith("text/html")
