"""Fixtures for the dashboard tests: one real `ilcrc serve` and one Debian Chromium per test session (so one of
each per xdist worker), and a fresh page per test that fails the test on console errors.

The service is shared by every module that does not bring its own, so a test creates the runs it looks at
(a module fixture such as `trio` creates them once for its module), finds them by id, name or the ids it
launched, and never assumes that the store holds only its runs. After each module the shared service's queued
and running runs are cancelled, so that the next module's runs do not wait behind them. A module whose checks
read the whole store (a preset that picks among every run, a service with another setting) brings its own:

    @pytest.fixture(scope="module")
    def service(tmp_path_factory):
        yield from own_service(tmp_path_factory, "rig-compare")   # a fresh SQLite file for this module
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Browser, ConsoleMessage, Page, Response, expect

from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService, live_service
from tests.viewer.browser import ARTIFACTS, hide_software_notice

VIEWPORT = {"width": 1280, "height": 800}
WAIT_MS = 60_000
"""How long an action, a wait or an `expect` waits for its event before it fails with what it saw (Playwright's
own default for `expect` is 5 s, which a busy machine exceeds)."""
expect.set_options(timeout=WAIT_MS)
RETRIED = (
    ("POST", re.compile(r"/api/designs/preview")),
    ("GET", re.compile(r"/api/runs/\d+/analysis")),
)
"""Requests the dashboard asks again when they are refused with 429 (their pool's slots busy): the protocol, not
an error. The launch preview's one slot can be busy with the preview of a page just reloaded or closed
(tests/browser/test_preview.py); a run's design analysis shares the design pool with every other analysis,
which a page of an earlier test may have left computing (web/js/api.js, `whenFree`)."""


@dataclass
class Watch:
    """What went wrong in the page: console errors, uncaught exceptions and HTTP errors.

    Failed HTTP responses are checked against `allowed` ((method, path prefix, status)) instead of
    through Chromium's "Failed to load resource" console line, which does not say which request failed.
    Messages from the embedded 3D view (another origin) are the viewer's and are not counted here. A 429 of a
    request in RETRIED is the protocol (the dashboard says "busy" and asks again) and is not counted either.
    """

    origin: str
    errors: list[str] = field(default_factory=list)
    allowed: set[tuple[str, str, int]] = field(default_factory=set)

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
        if res.status == 429 and any(method == m and p.fullmatch(path.split("?")[0]) for m, p in RETRIED):
            return
        if not any(method == m and path.startswith(p) and res.status == s for m, p, s in self.allowed):
            self.errors.append(f"http: {method} {path} -> {res.status}")


def own_service(
    tmp_path_factory: pytest.TempPathFactory, name: str, *, workers: int = 2, env: Mapping[str, str] | None = None
) -> Iterator[LiveService]:
    """A service of the calling module's own, on a fresh SQLite file: `yield from` it in a module-scoped
    `service` fixture."""
    with live_service(tmp_path_factory.mktemp(name), workers=workers, env=env) as svc:
        yield svc


_SHARED = pytest.StashKey[LiveService]()


@pytest.fixture(scope="session")
def service(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    """The service the modules of this worker share (see the module docstring)."""
    with live_service(tmp_path_factory.mktemp("dashboard"), workers=2) as svc:
        request.config.stash[_SHARED] = svc
        yield svc
        del request.config.stash[_SHARED]


@pytest.fixture(scope="module", autouse=True)
def _active_runs_end_with_their_module(request: pytest.FixtureRequest) -> Iterator[None]:
    """After the module, cancel whatever it left queued or running on the shared service (if it was started)."""
    yield
    svc = request.config.stash.get(_SHARED, None)
    if svc is not None and svc.proc.poll() is None:
        cancel_active_runs(svc)


def cancel_active_runs(svc: LiveService) -> list[int]:
    """Cancel every queued or running run of `svc`; their ids."""
    with httpx.Client(base_url=f"{svc.url}/api", timeout=30, headers=CLIENT_HEADERS) as api:
        active = [
            run["id"]
            for status in ("queued", "running")
            for run in api.get("/runs", params={"status": status, "limit": 500}).json()["data"]
        ]
        for run_id in active:
            api.post(f"/runs/{run_id}/cancel")  # 409 if it finished meanwhile: as good
    return active


@pytest.fixture
def watch(service: LiveService) -> Watch:
    return Watch(service.url)


@pytest.fixture
def page(request: pytest.FixtureRequest, browser: Browser, service: LiveService, watch: Watch) -> Iterator[Page]:
    """A fresh 1280×800 page in its own browser context (another size: tests/support/viewports.py); the test
    fails if the dashboard logged an error meanwhile. The run detail's embedded 3D view loads only when the test
    asks for it (`3d=1`, or its Show button), as for a user.

    Nothing is routed here: a `route` on a context sends every request of its pages through Playwright and
    keeps them out of Chromium's cache, which doubled Chromium's CPU per dashboard reload (0.79 against
    0.43 CPU-s)."""
    context = browser.new_context(viewport=getattr(request, "param", VIEWPORT))
    hide_software_notice(context)
    tab = context.new_page()
    tab.set_default_timeout(WAIT_MS)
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
