"""The dashboard under its Content-Security-Policy (service/headers.py), in Debian's Chromium against a real
`ilcrc serve`: launch a run from the form, compare two runs and export the plots (plotly's image export),
open the run detail with its analysis and the embedded 3D view, each with no violation reported, neither by
`securitypolicyviolation` events (in the page and in the view's frame) nor as a CSP error on the console. And
a page of another origin cannot frame the dashboard."""

from __future__ import annotations

import pytest
from playwright.sync_api import ConsoleMessage, Page, expect

from tests.browser.test_dashboard import RUN_TIMEOUT_MS, open_dashboard, submit
from tests.support.live_server import LiveService
from tests.viewer.browser import wait_connected

pytestmark = pytest.mark.browser

REPORT_VIOLATIONS = """
document.addEventListener("securitypolicyviolation", (e) => window.reportViolation(`${location.origin}: `
  + `${e.effectiveDirective} blocked ${e.blockedURI || "inline"} at ${e.sourceFile}:${e.lineNumber}`));
"""


def test_the_dashboard_works_under_its_policy_with_no_violation(page: Page, service: LiveService, api):
    seen: list[str] = []  # from every frame of every document the page loads, as they happen

    def on_console(message: ConsoleMessage) -> None:
        if "Content Security Policy" in message.text or "Refused to" in message.text:
            seen.append(f"console: {message.text}")

    page.on("console", on_console)
    page.context.expose_binding("reportViolation", lambda _source, text: seen.append(text))
    page.context.add_init_script(script=REPORT_VIOLATIONS)
    answer = page.goto(f"{service.url}/")
    assert answer is not None
    policy = answer.headers["content-security-policy"]
    assert "script-src 'self';" in policy and "unsafe-eval" not in policy, policy
    assert f"frame-src 127.0.0.1:{service.viewer_port}" in policy and "frame-ancestors 'self'" in policy
    expect(page.locator("#health")).to_contain_text("connected")

    # launch from the form and watch it finish (SSE, the runs table)
    page.fill("#f-name", "under the policy")
    page.fill("#f-trials", "20")
    page.click("#launch-btn")
    launched = page.locator("#runs-table tbody tr", has=page.get_by_role("button", name="under the policy"))
    expect(launched.locator(".progress")).to_have_attribute("data-status", "done", timeout=RUN_TIMEOUT_MS)

    # compare it with another run, and export both plots as images (plotly's toImage)
    other = submit(api, "the other", trials=20, weights={"q1": 1.0, "q2": 0.01, "r": 1.0})
    ids = [int(launched.get_attribute("data-id") or 0), other["id"]]
    open_dashboard(page, service, f"?view=compare&runs={','.join(map(str, ids))}")
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 2")
    with page.expect_download() as download:
        page.locator("#export-png").click()
    assert download.value.suggested_filename.endswith(".png")

    # the run detail: its plots, its analysis and the 3D view in its frame
    open_dashboard(page, service, f"?view=run&run={other['id']}&3d=1")
    wait_connected(page.locator("#viewer-3d iframe").content_frame, timeout_ms=90_000)
    page.wait_for_selector("#analysis-eigs .main-svg", timeout=120_000)
    assert page.evaluate("document.getElementById('detail-mse').data.length") > 0

    assert not seen, "\n".join(seen)


def test_another_origin_cannot_frame_the_dashboard(page: Page, service: LiveService):
    """A page of another origin frames the dashboard: the browser refuses to show it."""
    page.route(
        "http://framer.test/",
        lambda route: route.fulfill(
            content_type="text/html", body=f'<iframe id="f" src="{service.url}/" width="600" height="400"></iframe>'
        ),
    )
    refused = lambda frame: frame.url.startswith("chrome-error:")  # noqa: E731 - Chromium's page for a refused frame
    with page.expect_event("framenavigated", predicate=refused, timeout=30_000):
        page.goto("http://framer.test/")
    expect(page.frame_locator("#f").locator("#health")).to_have_count(0)
