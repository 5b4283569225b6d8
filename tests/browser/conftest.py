"""Fixtures for the dashboard tests: one real `ilcrc serve` (fresh SQLite file) and one Debian
Chromium per module, a fresh page per test that fails the test on console errors."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Browser, ConsoleMessage, Page, Response, sync_playwright

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service
from tests.viewer.browser import ARGS, ARTIFACTS, CHROMIUM, hide_software_notice

VIEWPORT = {"width": 1280, "height": 800}


@dataclass
class Watch:
    """What went wrong in the page: console errors, uncaught exceptions and HTTP errors.

    Failed HTTP responses are checked against `allowed` ((method, path prefix, status)) instead of
    through Chromium's "Failed to load resource" console line, which does not say which request failed.
    Messages from the embedded 3D view (another origin) are the viewer's and are not counted here. A launch
    preview refused with 429 (its one slot still busy with the preview of a page just reloaded or closed) is
    the protocol, not an error: the panel says "busy" and asks again (tests/browser/test_preview.py).
    """

    origin: str
    errors: list[str] = field(default_factory=list)
    allowed: set[tuple[str, str, int]] = field(default_factory=lambda: {("POST", "/api/designs/preview", 429)})

    def console(self, msg: ConsoleMessage) -> None:
        source = (msg.location or {}).get("url", "")
        if msg.type != "error" or "Failed to load resource" in msg.text:
            return
        if source and not source.startswith(self.origin):
            return
        self.errors.append(f"console: {msg.text} ({source})")

    def response(self, res: Response) -> None:
        if res.status < 400 or not res.url.startswith(self.origin):
            return
        path = res.url[len(self.origin) :]
        method = res.request.method
        if not any(method == m and path.startswith(p) and res.status == s for m, p, s in self.allowed):
            self.errors.append(f"http: {method} {path} -> {res.status}")


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    with live_service(tmp_path_factory.mktemp("dashboard"), workers=2) as svc:
        yield svc


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def watch(service: LiveService) -> Watch:
    return Watch(service.url)


@pytest.fixture
def page(request: pytest.FixtureRequest, browser: Browser, service: LiveService, watch: Watch) -> Iterator[Page]:
    """A fresh 1280×800 page (another size with `@pytest.mark.parametrize("page", [{"width": ..., "height": ...}],
    indirect=True)`); the test fails if the dashboard logged an error meanwhile. The embedded 3D view loads only
    in tests marked `view3d`."""
    context = browser.new_context(viewport=getattr(request, "param", VIEWPORT))
    hide_software_notice(context)
    if request.node.get_closest_marker("view3d") is None:
        # the run detail's embedded view, left unloaded: in software WebGL a playing view takes about 1.9 cores
        # (paused 0.4), which the other tests running beside it would wait for
        context.route(f"http://127.0.0.1:{service.viewer_port}/**", lambda route: route.abort())
    tab = context.new_page()
    tab.set_default_timeout(30_000)
    tab.on("console", watch.console)
    tab.on("pageerror", lambda exc: watch.errors.append(f"pageerror: {exc}"))
    tab.on("response", watch.response)
    yield tab
    context.close()
    assert not watch.errors, "\n".join(watch.errors)


@pytest.fixture
def api(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=CLIENT_HEADERS) as client:
        yield client


@pytest.fixture(scope="session")
def artifacts() -> Path:
    """Where the screenshots go (test-artifacts/ at the repository root)."""
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS
