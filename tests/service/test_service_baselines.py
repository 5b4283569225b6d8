"""A classical baseline through a real `ilcrc serve` and SQLite file: submitted, run, listed with its family
beside the paper's runs, its metrics the engine's, its analysis its convergence condition; a bad parameter 422."""

from __future__ import annotations

import httpx
import numpy as np
import pytest

from ilcrc.engine import run as engine_run
from tests.support.api import wait_status
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # runs of the baselines, stored

SPEC = {"scheme": {"family": "plug-in-rc"}, "learning": {"gamma": 0.5, "lead": 3}, "trials": 40}


def test_a_baseline_run_is_stored_listed_and_analysed(service: LiveService, api: httpx.Client) -> None:
    paper = api.post(
        "/runs",
        json={
            "spec": {"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "trials": 40},
            "tags": ["paper-vs-classical"],
        },
    )
    created = api.post("/runs", json={"spec": SPEC, "tags": ["paper-vs-classical"]})
    assert created.status_code == 202, created.text
    run_id = created.json()["id"]
    assert created.json()["scheme"] == {"family": "plug-in-rc", "mode": "rc"}
    assert created.json()["name"] == "plug-in-rc"
    done = wait_status(service.url, run_id, {"done", "failed"})
    assert done["status"] == "done", done["error"]
    wait_status(service.url, paper.json()["id"], {"done", "failed"})

    listed = api.get("/runs", params={"tag": "paper-vs-classical"}).json()["data"]
    assert {tuple(sorted(r["scheme"].items())) for r in listed} == {
        (("family", "plug-in-rc"), ("mode", "rc")),
        (("error_path", "current"), ("mode", "rc"), ("models", 1)),
    }
    assert [r["id"] for r in api.get("/runs", params={"mode": "rc", "tag": "paper-vs-classical"}).json()["data"]]

    metrics = api.get(f"/runs/{run_id}/metrics").json()
    direct = engine_run(SPEC)
    np.testing.assert_allclose(metrics["mse"], direct.mse, rtol=1e-9)
    assert done["summary"]["final_mse"] < 1e-3 * done["summary"]["first_mse"]

    analysis = api.get(f"/runs/{run_id}/analysis")
    assert analysis.status_code == 200, analysis.text
    condition = analysis.json()["axes"]["x"]["condition"]
    assert condition["converges"] and condition["norm"] < 1.0


def test_a_bad_learning_parameter_is_a_422_naming_it(api: httpx.Client) -> None:
    answer = api.post("/runs", json={"spec": {"scheme": {"family": "gradient"}, "learning": {"beta": -1.0}}})
    assert answer.status_code == 422
    locs = [err["loc"] for err in answer.json()["detail"]]
    assert ["body", "spec", "learning", "beta"] in locs, answer.text
