"""Debian's Chromium through Playwright, as the browser tests of the viewer use it."""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from playwright.sync_api import Browser, BrowserContext, Frame, FrameLocator, Page, sync_playwright

CHROMIUM = str(Path(__file__).resolve().parents[1] / "support" / "chromium")
"""Debian's package (/usr/bin/chromium), through a wrapper that keeps it at nice 10; Playwright's own browser
download is never used."""
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    # Chromium 156 loads its omnibox popup (a WebUI page, chrome://omnibox-popup.top-chrome/) in a renderer of
    # its own for each new context, hidden in headless: about 0.6 CPU-s a test's page, as much as the dashboard.
    "--disable-features=WebUIOmniboxPopup,WebUIOmniboxAimPopup,WebUIOmniboxFullPopup",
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


HIDE_SOFTWARE_NOTICE = """
new MutationObserver(() => {
  for (const note of document.querySelectorAll(".mantine-Notification-root")) {
    if (note.style.display !== "none" && note.textContent.includes("Software WebGL rendering detected")) {
      note.style.display = "none";
    }
  }
}).observe(document, { childList: true, subtree: true });
"""


def hide_software_notice(target: BrowserContext | Page) -> None:
    """Keep viser's "Software WebGL rendering detected" notice out of sight in every frame of `target`'s pages.

    This headless Chromium renders WebGL in software by design (`--disable-gpu`). The notice comes at any time,
    up to seconds after the view connects, and would cover a corner of the view in screenshots and clicks;
    waiting for it to close it cost each test that opens a view about 5 s."""
    target.add_init_script(script=HIDE_SOFTWARE_NOTICE)


def wait_connected(frame: Page | Frame | FrameLocator, timeout_ms: float = 60_000) -> None:
    """Wait for the view's panel label: it arrives over the websocket."""
    frame.get_by_text(PANEL_LABEL).first.wait_for(timeout=timeout_ms)
