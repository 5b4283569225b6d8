"""Rig effects through a real `ilcrc serve`: a run with every effect on is done with the engine's numbers
and a summary that says the drive saturated; a rig the axis cannot have is a 422 naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import run as engine_run
from tests.support.api import wait_status
from tests.support.live_server import LiveService

EVERY_EFFECT = {
    name: {}
    for name in (
        "random_disturbance",
        "reset_error",
        "friction",
        "saturation",
        "rate_limit",
        "quantisation",
        "delay",
        "resonance",
        "coloured_noise",
    )
}
RC = {"mode": "rc", "models": 2, "error_path": "previous"}


def test_a_run_with_every_effect_is_done_and_says_it_saturated(api, service: LiveService):
    spec = {"scheme": RC, "axes": {"y": {}}, "rig": EVERY_EFFECT}
    created = api.post("/runs", json={"spec": spec, "name": "rig"})
    assert created.status_code == 202, created.text
    done = wait_status(service.url, created.json()["id"], {"done", "failed"}, timeout=300)
    assert done["status"] == "done", done["error"]
    assert done["spec"]["rig"] == EVERY_EFFECT  # as submitted: each effect at its default
    direct = engine_run(spec)
    summary = done["summary"]
    assert summary["saturated_fraction"] == pytest.approx(direct.summary()["saturated_fraction"])
    assert summary["saturated_fraction"] > 0.5
    assert summary["final_mse"] == pytest.approx(direct.summary()["final_mse"], rel=1e-6)
    metrics = api.get(f"/runs/{done['id']}/metrics").json()
    np.testing.assert_allclose(metrics["mse"], direct.mse, rtol=1e-6)


def test_a_run_without_a_rig_has_no_saturation_in_its_summary(api, service: LiveService):
    created = api.post("/runs", json={"spec": {"scheme": RC, "trials": 2, "axes": {"x": {}}}}).json()
    done = wait_status(service.url, created["id"], {"done", "failed"})
    assert done["status"] == "done" and done["summary"]["saturated_fraction"] is None


@pytest.mark.parametrize(
    ("rig", "loc", "says"),
    [
        ({"saturation": {"limit": -2.0}}, ["body", "spec", "rig", "saturation", "limit"], "greater than 0"),
        ({"delay": {"samples": 250}}, ["body", "spec", "rig", "delay", "samples"], "not shorter than a trial"),
        ({"saturation": {"limit": 2.0}}, ["body", "spec", "rig", "saturation", "limit"], "the reference needs"),
    ],
)
def test_a_rig_the_axis_cannot_have_is_422_naming_the_field(api, rig, loc, says):
    response = api.post("/runs", json={"spec": {"scheme": RC, "rig": rig}})
    assert response.status_code == 422, response.text
    matching = [e for e in response.json()["detail"] if e["loc"][: len(loc)] == loc]
    assert matching and any(says in e["msg"] for e in matching), response.json()


def test_the_spectrum_of_a_disturbed_run_shows_error_that_does_not_repeat(api, service: LiveService):
    spec = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 30, "axes": {"x": {}}}
    nominal = api.post("/runs", json={"spec": spec}).json()
    disturbed = api.post("/runs", json={"spec": {**spec, "rig": {"random_disturbance": {}}}}).json()
    shares = []
    for created in (nominal, disturbed):
        assert wait_status(service.url, created["id"], {"done", "failed"})["status"] == "done"
        body = api.get(f"/runs/{created['id']}/spectrum").json()
        assert body["trials"] == [21, 30]
        x = body["axes"]["x"]
        assert len(x["frequency_hz"]) == 101 and len(x["repeating"][0]) == len(x["non_repeating"][0]) == 101
        shares.append(x["repeating_share"][0])
    assert shares[0] > 0.9 and shares[1] < 0.4
    assert api.get(f"/runs/{nominal['id']}/spectrum", params={"trials": 1}).status_code == 422
