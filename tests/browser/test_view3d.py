"""The 3D view in the run detail, in Debian's Chromium against a real `ilcrc serve`, at 1024×768: one trial
control shared by the dashboard and the view (moving either moves both, and the iframe is never reloaded for it),
a link with `play=0` that shows still trials until the view's Play is pressed, the view's controls folded when
embedded (at device pixel ratio 2 too), a larger view and full screen on demand, and the view's own page on the
viewer's port, playing the trial it asked for. That the panel clears the gantry and the labels do not overlap
(viser draws them in WebGL, out of the DOM's reach) is computed and checked in test_view_screen.py.

The tests that only read the view open it paused (`play=0`): a playing view renders every frame in software
WebGL (about 1.9 cores a tab; paused, 0.4)."""

from __future__ import annotations

import re
from collections.abc import Iterator

import httpx
import pytest
from playwright.sync_api import Browser, Page, expect

from ilcrc.viewer import page_url
from tests.browser.conftest import WAIT_MS
from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.support.live_server import LiveService
from tests.support.view3d import FOLDER, the_view, view_state, wait_tab, wait_view
from tests.support.viewports import at_narrow, size_of
from tests.viewer.browser import ARTIFACTS, PANEL_LABEL, hide_software_notice, wait_connected

pytestmark = pytest.mark.browser
SCREENSHOTS = ARTIFACTS  # copied to docs/screenshots/ by hand when the dashboard changes: CI writes no tracked file
TRIALS = 12


@pytest.fixture(scope="module")
def done_run(service: LiveService) -> dict:
    body = {"spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": TRIALS}, "name": "3d"}
    with httpx.Client(base_url=f"{service.url}/api", headers={"X-Requested-With": "ilcrc"}, timeout=30) as api:
        created = api.post("/runs", json=body)
        assert created.status_code == 202, created.text
        (run,) = wait_finished(api, [created.json()["id"]])
    assert run["status"] == "done"
    return run


def iframe_src(page: Page) -> str:
    return page.evaluate("() => document.querySelector('#viewer-3d iframe')?.src || ''")


@at_narrow
def test_one_trial_control_for_the_dashboard_and_the_view(page: Page, service, done_run):
    run_id = done_run["id"]
    loads: list[str] = []
    page.on("framenavigated", lambda f: loads.append(f.url) if f != page.main_frame else None)
    open_dashboard(page, service, f"?view=run&run={run_id}&trial=2&play=0&3d=1")
    frame = the_view(page)
    assert wait_view(service, page, trial=2, playing=False)["run"] == run_id  # play=0: a still view
    assert "play=0" in page.url  # the link keeps it
    first_loads, first_src = len(loads), iframe_src(page)
    assert "trial%2F2" in first_src and "play%2F0" in first_src

    # the dashboard's slider moves the view, without reloading it (the view has this run: show() says no load)
    assert page.evaluate(f"() => window.ilcrcViewer.show({run_id}, 7)") is False
    page.locator("#trial-slider").fill("7")
    wait_view(service, page, trial=7, playing=False)  # a trial moved to in a still view stays still
    page.locator("button[aria-label='next trial']").click()
    wait_view(service, page, trial=8)
    assert len(loads) == first_loads and iframe_src(page) == first_src, loads

    # the view's own Trial slider moves the dashboard (its controls are folded: open them first)
    expect(frame.get_by_text(FOLDER)).to_be_visible()
    expect(frame.get_by_text("Speed", exact=True)).to_be_hidden()
    frame.get_by_text(FOLDER).click()
    trial_thumb = frame.get_by_role("slider").first
    expect(trial_thumb).to_be_visible()
    trial_thumb.focus()
    trial_thumb.press("ArrowLeft")
    trial_thumb.press("ArrowLeft")
    expect(page.locator("#trial-slider")).to_have_value("6")
    expect(page.locator("#trial-text")).to_contain_text(f"6 of {TRIALS}")
    assert "trial=6" in page.url
    assert view_state(service, page)["moves"] >= 1
    assert len(loads) == first_loads, loads
    page.locator("#viewer-3d").scroll_into_view_if_needed()
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / f"run-detail-{size_of(page)}.png"))

    # Play plays the trial, and the next trial it is moved to plays too
    frame.get_by_role("button", name="Play").click()
    wait_view(service, page, trial=6, playing=True)
    expect(frame.get_by_role("button", name="Pause")).to_be_visible()
    page.locator("button[aria-label='next trial']").click()
    wait_view(service, page, trial=7, playing=True)


@at_narrow  # the narrower page: less room
def test_larger_and_full_screen_on_demand(page: Page, service, done_run):
    open_dashboard(page, service, f"?view=run&run={done_run['id']}&play=0&3d=1")
    the_view(page)
    assert f"trial%2F{TRIALS}" in iframe_src(page)  # no trial asked for: the view opens on the run's last one
    small = page.locator("#viewer-3d").bounding_box()
    page.locator("#viewer-larger").click()
    expect(page.locator("#viewer-larger")).to_have_attribute("aria-pressed", "true")
    large = page.locator("#viewer-3d").bounding_box()
    main = page.locator("main").bounding_box()
    assert large["width"] > 0.9 * (main["width"] - 28) and large["width"] > 1.5 * small["width"]
    assert large["height"] > small["height"]
    page.locator("#viewer-fullscreen").click()
    page.wait_for_function("() => document.fullscreenElement?.id === 'viewer-3d'")
    page.evaluate("document.exitFullscreen()")
    page.wait_for_function("() => !document.fullscreenElement")
    page.locator("#viewer-larger").click()
    expect(page.locator("#viewer-larger")).to_have_attribute("aria-pressed", "false")


def test_the_embedded_views_controls_start_folded_at_device_pixel_ratio_2(browser: Browser, service, done_run):
    """At ratio 2 the view's canvas is wider in device pixels than a small view's (what the view reports), so
    only the page's `embed` says it is embedded (at ratio 1: test_one_trial_control_...)."""
    context = browser.new_context(viewport={"width": 1440, "height": 900}, device_scale_factor=2)
    context.set_default_timeout(WAIT_MS)
    try:
        page = context.new_page()
        open_dashboard(page, service, f"?view=run&run={done_run['id']}&play=0&3d=1")
        frame = page.locator("#viewer-3d iframe").content_frame
        expect(frame.get_by_text(PANEL_LABEL).first).to_be_visible()
        expect(frame.get_by_text(FOLDER)).to_be_visible()
        expect(frame.get_by_text("Speed", exact=True)).to_be_hidden()
    finally:
        context.close()


def test_the_views_own_page_plays_the_trial_it_asks_for(browser: Browser, service, done_run):
    """viser's own page on the viewer port (no dashboard): the requested trial, controls open, playing."""
    context = browser.new_context(viewport={"width": 1100, "height": 700})
    context.set_default_timeout(WAIT_MS)
    hide_software_notice(context)
    try:
        page = context.new_page()
        page.goto(page_url("127.0.0.1", service.viewer_port, done_run["id"], TRIALS, tab="own-page"))
        wait_connected(page)
        expect(page.get_by_text(f"Trial {TRIALS} of {TRIALS} · view", exact=True)).to_be_visible()  # the header
        expect(page.get_by_text(re.compile(f"^Trial {TRIALS} of {TRIALS} · MSE"))).to_be_visible()  # controls open
        assert wait_tab(service, "own-page", trial=TRIALS, playing=True)["run"] == done_run["id"]
        page.screenshot(path=str(ARTIFACTS / "viewer-gantry.png"))
    finally:
        context.close()


@pytest.fixture(scope="module", autouse=True)
def _screenshots() -> Iterator[None]:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    yield
