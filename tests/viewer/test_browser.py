"""The viewer in Debian's Chromium, served by a real `ilcrc serve`: embedded in the dashboard's run
detail (which drives it), and on its own page. Screenshots go to test-artifacts/."""

from __future__ import annotations

import re
import time

import httpx
import pytest
from playwright.sync_api import Browser

from ilcrc.viewer import page_url
from tests.support.live_server import live_service

from .browser import ARTIFACTS, chromium, hide_software_notice, wait_connected
from .conftest import SPEC, TRIALS

pytestmark = pytest.mark.browser


def wait_done(url: str, run_id: int, timeout: float = 90.0) -> None:
    """Poll the run until it is done."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = httpx.get(f"{url}/api/runs/{run_id}").json()["status"]
        if status == "done":
            return
        if status in ("failed", "cancelled"):
            raise RuntimeError(f"run {run_id} ended {status}")
        time.sleep(0.5)
    raise TimeoutError(f"run {run_id} not done within {timeout} s")


def check_dashboard(browser: Browser, url: str, run_id: int) -> None:
    """The run detail embeds the view of its trial, and choosing another trial shows that one."""
    page = browser.new_page(viewport={"width": 1400, "height": 900})
    hide_software_notice(page)
    page.goto(f"{url}/?view=run&run={run_id}&trial=2")
    src = "(document.querySelector('#viewer-3d iframe')?.src || '')"
    page.wait_for_function(f"() => {src}.includes('run%2F{run_id}%2Ftrial%2F2')", timeout=30_000)
    frame = page.locator("#viewer-3d iframe").content_frame
    wait_connected(frame)
    page.wait_for_timeout(2_500)
    page.locator("#viewer-3d iframe").screenshot(path=str(ARTIFACTS / "viewer-dashboard.png"))

    # another trial of the same run moves the open view through the service: no reload
    assert page.evaluate(f"() => window.ilcrcViewer.show({run_id}, 3)") is False
    page.locator("#trial-slider").fill("3")
    tab = page.evaluate("window.ilcrcViewer.tab")
    deadline = time.monotonic() + 10
    while httpx.get(f"{url}/api/viewer/tabs/{tab}").json().get("trial") != 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert httpx.get(f"{url}/api/viewer/tabs/{tab}").json()["trial"] == 3
    assert "trial%2F2" in page.evaluate(f"() => {src}")
    page.close()


def check_own_page(browser: Browser, viewer_port: int, run_id: int) -> None:
    """The viewer's own page shows the requested trial with the gantry in view."""
    page = browser.new_page(viewport={"width": 1100, "height": 700})
    hide_software_notice(page)
    page.goto(page_url("127.0.0.1", viewer_port, run_id, TRIALS))
    wait_connected(page)
    page.get_by_text(f"Trial {TRIALS} of {TRIALS} · view", exact=True).wait_for()  # the panel's header
    page.get_by_text(re.compile(f"^Trial {TRIALS} of {TRIALS} · MSE")).wait_for()  # the status, controls open
    page.wait_for_timeout(1_000)
    page.screenshot(path=str(ARTIFACTS / "viewer-gantry.png"))
    page.close()


def test_the_gantry_in_chromium_embedded_and_on_its_own_page(tmp_path) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    with live_service(tmp_path, workers=1) as svc:
        run_id = httpx.post(f"{svc.url}/api/runs", json={"spec": SPEC, "name": "browser"}).json()["id"]
        wait_done(svc.url, run_id)
        with chromium() as browser:
            check_dashboard(browser, svc.url, run_id)
            check_own_page(browser, svc.viewer_port, run_id)
