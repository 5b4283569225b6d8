"""The viewer in Debian's Chromium: directly, and embedded in the dashboard's run detail."""

from __future__ import annotations

import time

import httpx
import pytest

from ilcrc.viewer import ViewerHandle, page_url
from tests.support.live_server import live_service

from .browser import ARTIFACTS, chromium_page, wait_connected
from .conftest import SPEC

pytestmark = pytest.mark.browser


def test_the_gantry_shows_in_chromium(viewer: ViewerHandle) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    with chromium_page() as page:
        page.goto(page_url("127.0.0.1", viewer.port, 1, 2))
        wait_connected(page)
        page.wait_for_timeout(1_500)
        page.screenshot(path=str(ARTIFACTS / "viewer-gantry.png"))
        sessions = list(viewer.sessions().values())
        assert [(s.run_id, s.frames.signals.trial) for s in sessions] == [(1, 2)]
        assert sessions[0].frames_sent > 10


def wait_done(url: str, run_id: int, timeout: float = 90.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = httpx.get(f"{url}/api/runs/{run_id}").json()["status"]
        if status == "done":
            return
        if status in ("failed", "cancelled"):
            raise RuntimeError(f"run {run_id} ended {status}")
        time.sleep(0.5)
    raise TimeoutError(f"run {run_id} not done within {timeout} s")


def test_the_dashboards_run_detail_drives_the_embedded_view(tmp_path) -> None:
    ARTIFACTS.mkdir(exist_ok=True)
    with live_service(tmp_path, workers=1) as svc:
        run_id = httpx.post(f"{svc.url}/api/runs", json={"spec": SPEC, "name": "browser"}).json()["id"]
        wait_done(svc.url, run_id)
        with chromium_page(1400, 900) as page:
            page.goto(f"{svc.url}/?view=run&run={run_id}&trial=2")
            frame_element = page.locator("#viewer-3d iframe")
            page.wait_for_function(
                "() => (document.querySelector('#viewer-3d iframe')?.src || '').includes('trial%2F2')", timeout=30_000
            )
            assert f"run%2F{run_id}%2Ftrial%2F2" in frame_element.get_attribute("src")
            wait_connected(frame_element.content_frame)
            page.wait_for_timeout(1_500)
            frame_element.screenshot(path=str(ARTIFACTS / "viewer-dashboard.png"))

            page.evaluate("k => window.ilcrcViewer.show(%d, k)" % run_id, 3)
            page.wait_for_function("() => document.querySelector('#viewer-3d iframe').src.includes('trial%2F3')")
            wait_connected(frame_element.content_frame)
