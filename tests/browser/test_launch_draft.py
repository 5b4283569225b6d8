"""The launch panel kept over a reload (Debian's Chromium, a real `ilcrc serve`): what a user typed into the
form, a classical family and its parameters included, is there again after the page reloads, and the preview
follows it; another tab starts from the defaults."""

from __future__ import annotations

import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import open_dashboard
from tests.browser.test_preview import settled

pytestmark = pytest.mark.browser


def test_a_reload_keeps_the_launch_form(page: Page, service) -> None:
    open_dashboard(page, service)
    settled(page)
    page.locator("label.seg", has=page.locator("#f-mode-rc")).click()
    page.fill("#f-weights-q1", "10")
    page.fill("#f-trials", "50")
    page.fill("#f-name", "kept over a reload")
    page.fill("#f-tags", "draft, lab")
    page.locator('input[name="axes"][value="z"]').uncheck()
    settled(page)
    page.reload()
    expect(page.locator("#health")).to_contain_text("connected", timeout=30_000)
    expect(page.locator("#f-mode-rc")).to_be_checked()
    expect(page.locator("#f-weights-q1")).to_have_value("10")
    expect(page.locator("#f-trials")).to_have_value("50")
    expect(page.locator("#f-name")).to_have_value("kept over a reload")
    expect(page.locator("#f-tags")).to_have_value("draft, lab")
    expect(page.locator('input[name="axes"][value="z"]')).not_to_be_checked()
    expect(page.locator("#clone-note")).to_be_hidden()
    settled(page)
    expect(page.locator("#preview-body")).to_contain_text("Axis X Y")  # the preview is of the kept spec

    page.select_option("#f-family", "phase-lead")
    page.fill("#f-learning-gamma", "12")
    page.reload()
    expect(page.locator("#health")).to_contain_text("connected", timeout=30_000)
    expect(page.locator("#f-family")).to_have_value("phase-lead")
    expect(page.locator("#f-learning-gamma")).to_have_value("12")

    other = page.context.new_page()  # sessionStorage is the tab's: a new tab starts afresh
    open_dashboard(other, service)
    expect(other.locator("#f-family")).to_have_value("internal-model")
    expect(other.locator("#f-name")).to_have_value("")
    other.close()
