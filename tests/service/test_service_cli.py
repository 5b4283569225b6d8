"""`ilcrc submit | runs | show | sweep` over ilcrc.client, and the viewer's source, against the live service."""

from __future__ import annotations

import json
import subprocess
import sys

import httpx
import pytest
from sqlalchemy import create_engine

from ilcrc.client import ApiError, Client
from ilcrc.service.db import make_sessions
from ilcrc.service.viewer_source import StoreSource
from tests.support.api import DEFAULT_SPEC
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # the client's commands read and write runs

SPEC = {**DEFAULT_SPEC, "trials": 4, "axes": {"y": {}}}


def _ilcrc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ilcrc.cli", *args], capture_output=True, text=True, timeout=120)


def test_submit_wait_runs_show(service: LiveService, tmp_path):
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(json.dumps(SPEC))
    submitted = _ilcrc("submit", str(spec_file), "--wait", "--name", "cli", "--tag", "cli-submit", "--url", service.url)
    assert submitted.returncode == 0, submitted.stderr
    run_id = int(submitted.stdout.split()[2])
    assert f"submitted run {run_id} (queued)" in submitted.stdout and "done" in submitted.stdout

    listed = _ilcrc("runs", "--tag", "cli-submit", "--url", service.url)
    assert listed.returncode == 0 and "1 of 1 runs" in listed.stdout and "final MSE" in listed.stdout

    shown = _ilcrc("show", str(run_id), "--url", service.url)
    assert json.loads(shown.stdout) == httpx.get(f"{service.url}/api/runs/{run_id}").json()

    missing = _ilcrc("show", "9999", "--url", service.url)
    assert missing.returncode == 1 and "HTTP 404: run 9999 not found" in missing.stderr


def test_client_errors_carry_the_detail(service: LiveService):
    with Client(service.url) as api, pytest.raises(ApiError) as caught:
        api.submit({"scheme": {"mode": "rc", "models": 1, "error_path": "previous"}})
    assert caught.value.status == 422 and caught.value.detail[0]["loc"] == ["body", "spec", "scheme"]


def test_viewer_source_reads_what_the_api_serves(service: LiveService):
    with Client(service.url) as api:
        run = api.wait(api.submit(SPEC, name="for the viewer")["id"])
        engine = create_engine(service.database_url)
        source = StoreSource(make_sessions(engine).read)
        listed = {r["id"]: r for r in source.list_runs()}
        assert listed[run["id"]] == {"id": run["id"], "name": "for the viewer", "status": "done", "trials": 4}
        assert source.trial(run["id"], 2) == api.trial(run["id"], 2)
        assert source.spec(run["id"]) == run["spec"]
        engine.dispose()


def test_sweep_wait_prints_every_point_and_the_best(service: LiveService, tmp_path):
    body = {"spec": SPEC, "grid": {"weights.q1": [0.1, 10.0], "weights.r": [1.0]}, "name": "cli sweep"}
    sweep_file, out = tmp_path / "sweep.json", tmp_path / "done.json"
    sweep_file.write_text(json.dumps(body))
    done = _ilcrc("sweep", str(sweep_file), "--wait", "--json", str(out), "--url", service.url)
    assert done.returncode == 0, done.stderr
    assert "2 points, 2 runs" in done.stdout and "2/2 points" in done.stdout
    finished = json.loads(out.read_text())
    assert finished["status"] == "done" and finished["name"] == "cli sweep"
    best = finished["best"]
    assert f"best: {best['index']:>4}  done" in done.stdout and f"run {best['run_id']}" in done.stdout
    assert f"final MSE {best['final_mse']:.3e}" in done.stdout

    sweep_file.write_text(json.dumps({**body, "grid": {"weights.q9": [1.0]}}))
    refused = _ilcrc("sweep", str(sweep_file), "--url", service.url)
    assert refused.returncode == 1 and "HTTP 422" in refused.stderr and "weights.q9" in refused.stderr
    missing = _ilcrc("sweep", str(tmp_path / "nope.json"), "--url", service.url)
    assert missing.returncode != 0 and "nope.json" in missing.stderr
