"""The launch preview in Debian's Chromium against a real `ilcrc serve`, at 1024×768: as the weights move the
panel shows what the design predicts (the w₋ rule beside the computed poles, the slowest learning mode, ‖H‖∞, the
predicted MSE), one request after the typing stops, the older one aborted, the form never blocked; the service's
own numbers are the oracle (tests/service/test_service_preview.py checks them against the poles)."""

from __future__ import annotations

import pytest
from playwright.sync_api import Page, Request, Route, expect

from tests.browser.conftest import Watch
from tests.browser.test_dashboard import open_dashboard
from tests.support.viewports import at_narrow, size_of
from tests.viewer.browser import ARTIFACTS

pytestmark = pytest.mark.browser
SCREENSHOTS = ARTIFACTS  # copied to docs/screenshots/ by hand when the dashboard changes: CI writes no tracked file
PREVIEW = "/api/designs/preview"


def settled(page: Page) -> None:
    expect(page.locator("#launch-preview")).to_have_attribute("data-state", "done", timeout=60_000)


def rule_line(page: Page):
    return page.locator('#preview-body li[data-line="rule"]').first


@at_narrow
def test_the_preview_follows_the_weights_with_one_request_per_pause(page: Page, service, watch: Watch):
    sent: list[Request] = []
    aborted: list[Request] = []
    page.on("request", lambda r: sent.append(r) if r.url.endswith(PREVIEW) else None)
    page.on("requestfailed", lambda r: aborted.append(r) if r.url.endswith(PREVIEW) else None)
    open_dashboard(page, service)
    settled(page)
    # Fig. 15's defaults: q1 = 0.1, r = 1, N = 200, so c = 20 and w₋ = 0.0455
    expect(rule_line(page)).to_contain_text("c = q1·N/r = 20 (N = 200)")
    expect(rule_line(page)).to_contain_text("×0.0455 per trial")
    expect(page.locator('#preview-body li[data-line="slowest"]')).to_contain_text("trials to decay by 1/e")
    expect(page.locator('#preview-body li[data-line="hinf"]')).to_contain_text("‖H‖∞ =")
    assert page.evaluate("document.getElementById('preview-mse').data[0].y.length") == 200
    first = len(sent)

    q1 = page.locator("#f-weights-q1")
    q1.fill("")
    q1.press_sequentially("1000", delay=40)  # faster than the debounce: one request for the four keys
    assert q1.is_editable()
    settled(page)
    assert len(sent) - first == 1, [r.post_data for r in sent[first:]]
    expect(rule_line(page)).to_contain_text("c = q1·N/r = 2e5")
    expect(rule_line(page)).to_contain_text("×5.00e-6 per trial")

    # an edit while a preview is on its way aborts it; the answer shown is the newest spec's (the request
    # for q1 = 3 is held in the network so that it is still on its way when the next edit comes)
    held: list[Route] = []
    page.route(f"**{PREVIEW}", lambda r: held.append(r) if '"q1":3,' in (r.request.post_data or "") else r.continue_())
    q1.fill("3")
    expect(page.locator("#launch-preview")).to_have_attribute("data-state", "computing")
    assert len(held) == 1
    q1.fill("30")
    assert q1.is_editable()
    settled(page)
    assert len(aborted) >= 1 and '"q1":3,' in (aborted[-1].post_data or "")
    expect(rule_line(page)).to_contain_text("c = q1·N/r = 6000")

    # a bad value: the preview says why in the service's words, the form stays usable
    watch.allowed.add(("POST", PREVIEW, 422))
    q1.fill("-1")
    expect(page.locator("#preview-status")).to_contain_text("weights.q1", timeout=60_000)
    expect(page.locator("#preview-status")).to_contain_text("greater than 0")
    expect(page.locator("#preview-mse")).to_be_hidden()


@at_narrow
def test_the_preview_says_where_the_rule_does_not_hold(page: Page, service):
    open_dashboard(page, service)
    settled(page)
    page.locator("label.seg", has=page.locator("#f-mode-rc")).click()
    settled(page)
    expect(rule_line(page)).to_contain_text("does not apply")
    expect(rule_line(page)).to_contain_text("Section 3.1")
    expect(page.locator('#preview-body li[data-line="hinf"]')).to_contain_text("does not hold")
    # q2 as large as q1 (Fig. 15's q1 = 0.1): the panel says to read the computed value
    page.locator("label.seg", has=page.locator("#f-mode-ilc")).click()
    settled(page)
    page.locator("#f-weights-q2").fill("0.1")
    settled(page)
    expect(rule_line(page)).to_contain_text("q2 is not small beside q1")


@at_narrow
def test_screenshot_of_the_launch_preview(page: Page, service):
    open_dashboard(page, service)
    settled(page)
    page.locator("#f-weights-q1").fill("10")
    settled(page)
    page.locator("#launch-preview").evaluate('e => e.scrollIntoView({block: "center"})')
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / f"launch-preview-{size_of(page)}.png"))
