"""Rig effects through a real `ilcrc serve`: a run with every effect on is done with the engine's numbers
and a summary that says the drive saturated; a rig the axis cannot have is a 422 naming the field; a
trial's rig signals (GET /runs/{id}/rig/{k}) are the ones its simulation drew and met."""

from __future__ import annotations

import numpy as np
import pytest

from ilcrc.engine import run as engine_run
from ilcrc.engine.plants import gantry_axis
from ilcrc.engine.rig.effects import RigSpec
from ilcrc.engine.rig.signals import band_limited, reset_states, rng_for
from tests.support.api import wait_status
from tests.support.live_server import LiveService

pytestmark = pytest.mark.store  # rig runs stored and read back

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


REPLAYED = {
    "random_disturbance": {},
    "reset_error": {},
    "friction": {},
    "saturation": {"limit": 4.6},  # just above the Y reference's 4.49: the learned input crosses it
    "quantisation": {},
    "delay": {"samples": 2},
    "coloured_noise": {},
    "seed": 5,
}


@pytest.mark.parametrize("scheme", [RC, {"mode": "ilc", "models": 2, "error_path": "current"}], ids=["rc", "ilc"])
def test_a_trials_rig_signals_are_the_ones_its_simulation_used(api, service: LiveService, scheme):
    trials = 8
    spec = {"scheme": scheme, "trials": trials, "axes": {"y": {}}, "noise": {"std": 1e-5, "seed": 3}, "rig": REPLAYED}
    created = api.post("/runs", json={"spec": spec}).json()
    assert wait_status(service.url, created["id"], {"done", "failed"}, timeout=300)["status"] == "done"
    direct = engine_run(spec).axes["y"]
    rig = RigSpec.model_validate(REPLAYED)
    stream = band_limited(
        rng_for(rig.seed, "y", "random_disturbance"), (trials * 200, 1), std=0.05, bandwidth_hz=5.0, dt=0.01, order=2
    ).reshape(trials, 200)
    x0, v0 = reset_states(
        rng_for(rig.seed, "y", "reset_error"), gantry_axis(), trials, position_std=1e-5, velocity_std=1e-4
    )
    saturated = []
    for k in range(1, trials + 1):
        body = api.get(f"/runs/{created['id']}/rig/{k}").json()
        assert body["trial"] == k and body["dt"] == 0.01
        y = {name: np.array(v) for name, v in body["axes"]["y"].items() if name != "reset_error"}
        # the engine's own signal functions, same seed: the random disturbance and (ILC) the reset error
        np.testing.assert_array_equal(y["random_disturbance"][0], stream[k - 1])
        if scheme["mode"] == "ilc":
            reset = body["axes"]["y"]["reset_error"]
            np.testing.assert_allclose(reset["position"], gantry_axis().c @ x0[k - 1], rtol=1e-12)
            np.testing.assert_array_equal(reset["velocity"], v0[k - 1])
        else:
            assert "reset_error" not in body["axes"]["y"]  # RC never resets
        # what acted on the axis beside the drive, as the simulation had it
        acting = y["disturbance"] + y["random_disturbance"] + y["friction"]
        np.testing.assert_allclose(acting[0], direct.rig["acting"][k - 1, :, 0], rtol=0, atol=1e-11)
        # the stored error, reproduced from the stored y and the regenerated measurement noise
        trial = api.get(f"/runs/{created['id']}/trials/{k}").json()["axes"]["y"]
        noise = y["noise"] + y["coloured_noise"] + y["quantisation"]
        np.testing.assert_allclose(np.array(trial["r"]) - trial["y"] - noise, trial["e"], rtol=0, atol=1e-13)
        saturated.append(float(np.mean(y["saturated"][0])))
    np.testing.assert_allclose(saturated, direct.rig["saturated"], rtol=0, atol=1e-12)
    if scheme["mode"] == "rc":
        assert max(saturated) > 0  # the saturation mask was exercised, not only its all-false case


def test_a_run_without_rig_effects_has_no_rig_signals(api, service: LiveService):
    created = api.post("/runs", json={"spec": {"scheme": RC, "trials": 2, "axes": {"x": {}}}}).json()
    assert wait_status(service.url, created["id"], {"done", "failed"})["status"] == "done"
    body = api.get(f"/runs/{created['id']}/rig/1").json()
    assert body["axes"] == {} and body["trials"] == 2
    missing = api.get(f"/runs/{created['id']}/rig/3")
    assert missing.status_code == 404 and "trial 3" in missing.json()["detail"]


def test_a_classical_baseline_refuses_rig_effects_it_would_not_simulate(api, service: LiveService):
    before = api.get("/runs").json()["count"]
    for spec, field in (
        ({"rig": {"friction": {}}}, "rig"),
        ({"axes": {"y": {"rig": {"saturation": {}}}}}, "axes.y.rig"),
    ):
        answer = api.post("/runs", json={"spec": {"scheme": {"family": "p-type"}, "trials": 2, **spec}})
        assert answer.status_code == 422, answer.text
        assert f"{field}: only the internal-model family simulates rig effects" in answer.text
    assert api.get("/runs").json()["count"] == before
