"""The rig effects in the dashboard (Debian's Chromium, a real `ilcrc serve`): the launch panel's switches send
them, a limit below the reference's need shows the service's message beside its field, and the run detail
draws the error's spectrum with the share that repeats."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import RUN_TIMEOUT_MS, open_dashboard, row, submit

pytestmark = pytest.mark.browser


def test_the_launch_panel_sends_the_effects_switched_on(page: Page, service, api, watch):
    watch.allowed.add(("POST", "/api/runs", 422))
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
