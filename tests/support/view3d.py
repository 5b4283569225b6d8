"""Helpers for the browser tests of the embedded 3D view: the connected view, and what it reports to the service
(`GET /api/viewer/tabs/{tab}`: run, trial, moves, playing, camera), waited for as an event.

    open_dashboard(page, service, f"?view=run&run={run_id}&trial=2&play=0")   # play=0: a still view
    view = the_view(page)                                                     # connected
    wait_view(service, page, trial=2, playing=False)                          # what the view shows
"""

from __future__ import annotations

import time
from typing import Any

import httpx
from playwright.sync_api import FrameLocator, Page

from tests.support.live_server import LiveService
from tests.viewer.browser import wait_connected

__all__ = ["FOLDER", "VIEW_WAIT_S", "the_view", "view_state", "wait_tab", "wait_view"]

FOLDER = "ilcrc · gantry pick-and-place"
"""The folder of the view's own controls (folded in an embedded view)."""
VIEW_WAIT_S = 60.0
"""How long the view gets to show what it was asked (a trial loaded and sent over its websocket)."""


def the_view(page: Page) -> FrameLocator:
    """The run detail's embedded view, once connected (its panel label has arrived over the websocket)."""
    frame = page.locator("#viewer-3d iframe").content_frame
    wait_connected(frame)
    return frame


def view_state(service: LiveService, page: Page) -> dict[str, Any]:
    """What the page's view reports now (`{"open": false}` before it connected)."""
    with httpx.Client(timeout=30) as client:
        return _tab(client, service, page.evaluate("window.ilcrcViewer.tab"))


def wait_view(service: LiveService, page: Page, *, timeout_s: float = VIEW_WAIT_S, **expected: Any) -> dict[str, Any]:
    """The page's view state once each field of `expected` has its value (trial=7, playing=False); an
    AssertionError with the last state seen after `timeout_s`."""
    return wait_tab(service, page.evaluate("window.ilcrcViewer.tab"), timeout_s=timeout_s, **expected)


def wait_tab(service: LiveService, tab: str, *, timeout_s: float = VIEW_WAIT_S, **expected: Any) -> dict[str, Any]:
    """`wait_view` for the view that names itself `tab` (a page of the viewer's own, opened with that token)."""
    deadline = time.monotonic() + timeout_s
    with httpx.Client(timeout=30) as client:  # one client: `httpx.get` builds a TLS context (~20 ms) each call
        while True:
            state = _tab(client, service, tab)
            if all(state.get(key) == value for key, value in expected.items()):
                return state
            if time.monotonic() > deadline:
                raise AssertionError(f"the view of tab {tab} did not report {expected} within {timeout_s} s: {state}")
            time.sleep(0.1)


def _tab(client: httpx.Client, service: LiveService, tab: str) -> dict[str, Any]:
    state: dict[str, Any] = client.get(f"{service.url}/api/viewer/tabs/{tab}").json()
    return state
