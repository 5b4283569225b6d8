"""Debian's Chromium through Playwright, as the browser tests of the viewer use it."""

from __future__ import annotations

import re
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from playwright.sync_api import Browser, Frame, FrameLocator, Page, sync_playwright
from playwright.sync_api import TimeoutError as PlaywrightTimeout

CHROMIUM = shutil.which("chromium") or "chromium"
"""Debian's package; Playwright's own browser download is never used."""
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


@contextmanager
def chromium() -> Iterator[Browser]:
    """Debian's Chromium, headless, through Playwright."""
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            yield browser
        finally:
            browser.close()


PANEL_LABEL = re.compile(r"· view$")
"""The view's label in its control panel's header ("Trial 3 of 12 · view"), set over the websocket: where
viser says "Connected" in a view that sets none."""


def wait_connected(frame: Page | Frame | FrameLocator, timeout_ms: float = 30_000) -> None:
    """Wait for the view's panel label (it arrives over the websocket), then dismiss the software-WebGL
    notice if it shows."""
    frame.get_by_text(PANEL_LABEL).first.wait_for(timeout=timeout_ms)
    dismiss_notice(frame, 5_000)


def dismiss_notice(frame: Page | Frame | FrameLocator, timeout_ms: float = 0) -> None:
    """Close viser's software-WebGL notice if it shows within `timeout_ms` (it is optional: hardware WebGL
    shows none, and under load it can come late)."""
    notice = frame.get_by_text("Software WebGL rendering detected")
    try:
        if timeout_ms > 0:
            notice.wait_for(timeout=timeout_ms)
        elif not notice.is_visible():
            return
    except PlaywrightTimeout:
        return
    frame.locator(".mantine-Notification-closeButton, button[aria-label='Close']").first.click()
    notice.wait_for(state="hidden")
