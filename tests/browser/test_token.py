"""The dashboard against a service that needs an API token: asked for on the first 401, kept, forgotten."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.browser.conftest import Watch, own_service
from tests.support.live_server import LiveService

pytestmark = pytest.mark.browser

TOKEN = "a-lab-token-for-the-browser-test"


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    """A service of its own that needs the token, and whose store holds this module's run only."""
    yield from own_service(tmp_path_factory, "token", workers=1, env={"ILCRC_API_TOKEN": TOKEN})


def test_a_launch_asks_for_the_token_retries_and_the_token_can_be_forgotten(
    page: Page, service: LiveService, watch: Watch
) -> None:
    watch.allowed.add(("POST", "/api/runs", 401))
    watch.allowed.add(("POST", "/api/designs/preview", 401))  # the preview waits for the token, without asking
    page.goto(f"{service.url}/")
    expect(page.locator("#health")).to_contain_text("connected")  # reading needs no token
    expect(page.locator("#forget-token")).to_be_hidden()
    expect(page.locator("#preview-status")).to_contain_text("API token", timeout=30_000)  # not asked for yet
    expect(dialog := page.locator("#token-dialog")).to_be_hidden()
    page.fill("#f-name", "with a token")
    page.press("#f-name", "Enter")

    expect(dialog).to_be_visible()
    expect(page.locator("#token-reason")).to_contain_text("API token")
    page.fill("#token-input", "not-the-token")
    page.click("#token-use")
    expect(page.locator("#token-reason")).to_contain_text("wrong API token")  # asked again
    expect(page.locator("#token-forget")).to_be_visible()
    page.fill("#token-input", TOKEN)
    page.click("#token-use")
    expect(dialog).to_be_hidden()
    expect(page.locator("#launch-preview")).to_have_attribute("data-state", "done", timeout=60_000)

    created = page.locator("#runs-table tbody tr", has=page.get_by_role("button", name="with a token"))
    expect(created).to_have_count(1)
    runs = httpx.get(f"{service.url}/api/runs").json()["data"]
    assert [r["name"] for r in runs] == ["with a token"]
    assert page.evaluate("localStorage.getItem('ilcrc.apiToken')") == TOKEN

    expect(page.locator("#forget-token")).to_be_visible()
    page.click("#forget-token")
    expect(page.locator("#forget-token")).to_be_hidden()
    assert page.evaluate("localStorage.getItem('ilcrc.apiToken')") is None
