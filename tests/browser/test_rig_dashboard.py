"""The rig effects in the dashboard (Debian's Chromium, a real `ilcrc serve`): the launch panel's switches send
them, a limit below the reference's need shows the service's message beside its field, and the run detail
draws the error's spectrum with the share that repeats and, at 1024×768, the trial's rig signals
(the random disturbance the simulation drew, friction, noise, where the drive saturated, the reset error),
following the trial slider; a run without rig effects says so."""

from __future__ import annotations

import re

import numpy as np
import pytest
from playwright.sync_api import Page, expect

from ilcrc.engine.rig.effects import RigSpec
from ilcrc.engine.rig.signals import band_limited, rng_for
from tests.browser.test_dashboard import RUN_TIMEOUT_MS, open_dashboard, row, submit
from tests.support.viewports import at_narrow, size_of

pytestmark = pytest.mark.browser


def test_the_launch_panel_sends_the_effects_switched_on(page: Page, service, api, watch):
    watch.allowed.add(("POST", "/api/runs", 422))
    watch.allowed.add(("POST", "/api/designs/preview", 422))  # the preview of the form with limit 2 names it too
    open_dashboard(page, service)
    expect(page.locator("#f-rig-saturation-limit")).to_be_hidden()
    page.check("#f-rig-saturation")
    page.fill("#f-rig-saturation-limit", "2")
    page.fill("#f-trials", "5")
    page.click("#launch-btn")
    expect(page.locator("#err-rig-saturation-limit")).to_contain_text("the reference needs")
    page.fill("#f-rig-saturation-limit", "8")
    page.check("#f-rig-friction")
    page.fill("#f-name", "rig from the form")
    page.click("#launch-btn")
    created = page.locator("#runs-table tbody tr", has=page.get_by_role("button", name="rig from the form"))
    expect(created.locator(".progress")).to_have_attribute("data-status", "done", timeout=RUN_TIMEOUT_MS)
    spec = api.get(f"/runs/{created.get_attribute('data-id')}").json()["spec"]
    assert spec["rig"] == {"saturation": {"limit": 8}, "friction": {"coulomb": 0.2, "viscous": 0.5}}


def test_the_run_detail_shows_the_error_spectrum_and_what_repeats(page: Page, service, api, artifacts):
    run = submit(api, "disturbed", trials=30, rig={"random_disturbance": {}})
    open_dashboard(page, service)
    row(page, run["id"]).get_by_role("button", name="disturbed", exact=True).click()
    expect(page).to_have_url(re.compile(rf"view=run.*run={run['id']}"))
    expect(page.locator("#spectrum-caption")).to_contain_text("Share of the MSE that repeats", timeout=60_000)
    traces = page.evaluate("document.getElementById('detail-spectrum').data.map(t => [t.name, t.x.length])")
    assert traces == [
        ["x repeating", 101],
        ["x non-repeating", 101],
        ["y repeating", 101],
        ["y non-repeating", 101],
        ["z repeating", 101],
        ["z non-repeating", 101],
    ]
    page.locator("#detail-spectrum").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "dashboard-run-spectrum.png"))


RIG = {
    "random_disturbance": {},
    "friction": {},
    "saturation": {"limit": 4.6},  # just above the Y reference's 4.49: RC-2's learned input crosses it
    "quantisation": {},
    "coloured_noise": {},
    "seed": 5,
}
RC2_PREVIOUS = {"mode": "rc", "models": 2, "error_path": "previous"}


def drawn(axis: str, trials: int) -> np.ndarray:
    """The random input disturbance the simulation drew on `axis`, per trial (the engine's own functions)."""
    rng = rng_for(RigSpec.model_validate(RIG).seed, axis, "random_disturbance")
    return band_limited(rng, (trials * 200, 1), std=0.05, bandwidth_hz=5.0, dt=0.01, order=2).reshape(trials, 200)


def rig_traces(page: Page) -> dict[str, list[float]]:
    return page.evaluate("() => Object.fromEntries(document.getElementById('detail-rig').data.map(t => [t.name, t.y]))")


@at_narrow
def test_the_run_detail_shows_the_trials_rig_signals_and_follows_the_slider(page: Page, service, api, artifacts):
    trials = 12
    run = submit(api, "rig signals", scheme=RC2_PREVIOUS, trials=trials, rig=RIG)
    assert run["status"] == "done", run["error"]
    saturating = next(
        k
        for k in range(1, trials + 1)
        if any(api.get(f"/runs/{run['id']}/rig/{k}").json()["axes"]["y"]["saturated"][0])
    )
    open_dashboard(page, service, f"?view=run&run={run['id']}&trial={saturating}")
    expect(page.locator("#rig-caption")).to_contain_text("saturated at", timeout=30_000)
    page.wait_for_function(
        f"() => document.getElementById('detail-rig').layout?.title.text === 'rig signals, trial {saturating}'"
    )
    shown = rig_traces(page)  # the Y axis first, the one the reference drives hardest
    assert set(shown) == {"Y random d", "Y friction", "Y noise (µm)", "Y saturated"}
    assert shown["Y random d"] == pytest.approx(
        drawn("y", trials)[saturating - 1].tolist(), abs=1e-15
    )  # what the run drew
    body = api.get(f"/runs/{run['id']}/rig/{saturating}").json()["axes"]["y"]
    assert len(shown["Y saturated"]) == sum(body["saturated"][0])
    expect(page.locator("#rig-caption")).to_contain_text(f"saturated at {sum(body['saturated'][0])} of 200 samples")
    page.locator("#detail-rig").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / f"dashboard-run-rig-{size_of(page)}.png"))

    # the previous trial: another draw of the random disturbance (it does not repeat), on the axis picked
    page.locator("#rig-axis label.seg", has=page.locator('input[value="x"]')).click()
    page.wait_for_function("() => document.getElementById('detail-rig')?.data?.some(t => t.name === 'X random d')")
    page.get_by_role("button", name="previous trial").click()
    page.wait_for_function(
        f"() => document.getElementById('detail-rig').layout.title.text === 'rig signals, trial {saturating - 1}'"
    )
    expect(page.locator("#rig-axis input[value='x']")).to_be_checked()
    assert rig_traces(page)["X random d"] == pytest.approx(drawn("x", trials)[saturating - 2].tolist(), abs=1e-15)


@at_narrow
def test_a_run_without_rig_effects_says_so_in_its_detail(page: Page, service, api):
    run = submit(api, "no rig", trials=3)
    open_dashboard(page, service, f"?view=run&run={run['id']}")
    expect(page.locator("#rig-caption")).to_contain_text("No rig effects")
    expect(page.locator("#detail-rig")).to_be_hidden()
    expect(page.locator("#rig-axis")).to_be_hidden()
