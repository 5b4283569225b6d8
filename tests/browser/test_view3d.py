"""The 3D view in the run detail, in Debian's Chromium against a real `ilcrc serve`, at 1440×900 and 1024×768:
one trial control shared by the dashboard and the view (moving either moves both, and the iframe is never
reloaded for it), the view's controls folded when embedded (at device pixel ratio 2 too), a larger view and
full screen on demand. That the panel clears the gantry and the labels do not overlap (viser draws them in
WebGL, out of the DOM's reach) is computed and checked in test_view_screen.py."""

from __future__ import annotations

import time
from collections.abc import Iterator

import httpx
import pytest
from playwright.sync_api import Browser, FrameLocator, Page, expect

from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.browser.test_first_use import SIZE_IDS, SIZES, size_of
from tests.support.live_server import LiveService
from tests.viewer.browser import ARTIFACTS, PANEL_LABEL, wait_connected

pytestmark = [pytest.mark.browser, pytest.mark.view3d]
at_both_sizes = pytest.mark.parametrize("page", SIZES, indirect=True, ids=SIZE_IDS)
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


def the_view(page: Page) -> FrameLocator:
    """The embedded view, once connected."""
    frame = page.locator("#viewer-3d iframe").content_frame
    wait_connected(frame)
    return frame


def view_state(service: LiveService, page: Page) -> dict:
    tab = page.evaluate("window.ilcrcViewer.tab")
    return httpx.get(f"{service.url}/api/viewer/tabs/{tab}", timeout=10).json()


def wait_view(service: LiveService, page: Page, trial: int, timeout_s: float = 15) -> dict:
    deadline = time.monotonic() + timeout_s
    while (state := view_state(service, page)).get("trial") != trial and time.monotonic() < deadline:
        time.sleep(0.2)
    assert state.get("trial") == trial, state
    return state


@at_both_sizes
def test_one_trial_control_for_the_dashboard_and_the_view(page: Page, service, done_run):
    run_id = done_run["id"]
    loads: list[str] = []
    page.on("framenavigated", lambda f: loads.append(f.url) if f != page.main_frame else None)
    open_dashboard(page, service, f"?view=run&run={run_id}&trial=2")
    frame = the_view(page)
    assert wait_view(service, page, 2)["run"] == run_id
    first_loads = len(loads)

    # the dashboard's slider moves the view, without reloading it
    page.locator("#trial-slider").fill("7")
    wait_view(service, page, 7)
    page.locator("button[aria-label='next trial']").click()
    wait_view(service, page, 8)
    assert len(loads) == first_loads, loads

    # the view's own Trial slider moves the dashboard (its controls are folded: open them first)
    frame.get_by_text("ilcrc · gantry pick-and-place").click()
    trial_thumb = frame.get_by_role("slider").first
    expect(trial_thumb).to_be_visible()
    trial_thumb.focus()
    trial_thumb.press("ArrowLeft")
    trial_thumb.press("ArrowLeft")
    expect(page.locator("#trial-slider")).to_have_value("6", timeout=10_000)
    expect(page.locator("#trial-text")).to_contain_text(f"6 of {TRIALS}")
    assert "trial=6" in page.url
    assert view_state(service, page)["moves"] >= 1
    assert len(loads) == first_loads, loads
    page.locator("#viewer-3d").scroll_into_view_if_needed()
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / f"run-detail-{size_of(page)}.png"))


@pytest.mark.parametrize("page", SIZES[1:], indirect=True, ids=SIZE_IDS[1:])  # the narrower page: less room
def test_larger_and_full_screen_on_demand(page: Page, service, done_run):
    open_dashboard(page, service, f"?view=run&run={done_run['id']}")
    the_view(page)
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


@pytest.mark.parametrize("scale", [1, 2])
def test_the_embedded_views_controls_start_folded(browser: Browser, service, done_run, scale: int):
    context = browser.new_context(viewport={"width": 1440, "height": 900}, device_scale_factor=scale)
    try:
        page = context.new_page()
        open_dashboard(page, service, f"?view=run&run={done_run['id']}")
        frame = page.locator("#viewer-3d iframe").content_frame
        expect(frame.get_by_text(PANEL_LABEL).first).to_be_visible(timeout=30_000)
        expect(frame.get_by_text("ilcrc · gantry pick-and-place")).to_be_visible()
        expect(frame.get_by_text("Speed", exact=True)).to_be_hidden()
    finally:
        context.close()


@pytest.fixture(scope="module", autouse=True)
def _screenshots() -> Iterator[None]:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    yield
