"""GET /api/runs/{id}/controller and `ilcrc export --run` against a real service: the stored run's designed
controller as JSON (the document the engine side writes for that spec), MAT (loadmat reads it) and C (a zip of the
header and source, which compile); an unknown run is a 404, a run with no stepped controller a 422."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import httpx
import pytest
import scipy.io

from ilcrc.export import controller_export, export_files, spec_hash
from tests.support.api import wait_status
from tests.support.live_server import LiveService

SPEC = {"scheme": {"mode": "ilc", "models": 2, "error_path": "previous"}, "trials": 2, "axes": {"x": {}, "z": {}}}


@pytest.fixture(scope="module")
def run_id(service: LiveService) -> int:
    created = httpx.post(f"{service.url}/api/runs", json={"spec": SPEC}, timeout=30)
    assert created.status_code == 202, created.text
    return created.json()["id"]


def _get(service: LiveService, run_id: int, fmt: str) -> httpx.Response:
    return httpx.get(f"{service.url}/api/runs/{run_id}/controller", params={"format": fmt}, timeout=120)


def test_the_json_export_is_the_engines_for_the_runs_spec(service: LiveService, run_id: int) -> None:
    response = _get(service, run_id, "json")
    assert response.status_code == 200, response.text
    assert response.headers["content-disposition"] == f'attachment; filename="run-{run_id}-controller.json"'
    served = response.json()
    local = json.loads(export_files(controller_export(SPEC, run_id=run_id), "json")["controller.json"])
    assert served == local
    assert served["spec_hash"] == spec_hash(SPEC) and served["run_id"] == run_id
    assert served["axis_names"] == ["x", "z"]


def test_the_mat_and_c_exports(service: LiveService, run_id: int, tmp_path: Path) -> None:
    mat = _get(service, run_id, "mat")
    assert mat.status_code == 200 and mat.headers["content-type"] == "application/x-matlab-data"
    loaded = scipy.io.loadmat(io.BytesIO(mat.content))
    assert int(loaded["x"][0, 0]["n_samples"][0, 0]) == 200 and str(loaded["spec_hash"][0]) == spec_hash(SPEC)
    c = _get(service, run_id, "c")
    assert c.status_code == 200 and c.headers["content-type"] == "application/zip"
    with zipfile.ZipFile(io.BytesIO(c.content)) as archive:
        assert sorted(archive.namelist()) == ["ilcrc_controller.c", "ilcrc_controller.h"]
        archive.extractall(tmp_path)
    done = subprocess.run(
        ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-c", "ilcrc_controller.c"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr


def test_ilcrc_export_run_writes_the_services_files(service: LiveService, run_id: int, tmp_path: Path) -> None:
    def export(run: int, fmt: str) -> subprocess.CompletedProcess[str]:
        cli = [sys.executable, "-m", "ilcrc.cli", "export", "--run", str(run), "--url", service.url]
        return subprocess.run(
            [*cli, "--out", str(tmp_path), "--format", fmt], capture_output=True, text=True, timeout=120
        )

    done = export(run_id, "c")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ilcrc_controller.c", "ilcrc_controller.h"]
    assert f"run {run_id}" in (tmp_path / "ilcrc_controller.h").read_text()
    missing = export(999999, "json")
    assert missing.returncode == 1 and "HTTP 404" in missing.stderr


def test_an_unknown_run_is_404_and_a_baseline_run_is_422(service: LiveService) -> None:
    assert _get(service, 999999, "json").status_code == 404
    baseline = httpx.post(
        f"{service.url}/api/runs", json={"spec": {"scheme": {"family": "p-type"}, "trials": 2}}, timeout=30
    )
    assert baseline.status_code == 202, baseline.text
    wait_status(service.url, baseline.json()["id"], {"done", "failed"})
    refused = _get(service, baseline.json()["id"], "c")
    assert refused.status_code == 422
    (error,) = refused.json()["detail"]
    assert error["loc"] == ["path", "run_id"] and "baseline family" in error["msg"]
    assert _get(service, baseline.json()["id"], "pdf").status_code == 422
