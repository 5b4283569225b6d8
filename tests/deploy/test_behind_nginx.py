"""The service behind a real nginx (Debian's) at `/ilcrc/`, configured with README's own block (the one after
`<!-- nginx-test -->`, its two upstream ports swapped for this test's), on loopback: Chromium loads the
dashboard through it, launches a run from the form, sees it done, follows a measured run's trial through the
proxied event stream and opens the run's 3D view, whose page and websocket go through the same proxy
(ILCRC_VIEWER_URL alone makes the view accept that origin)."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import httpx
import numpy as np
import pytest
from playwright.sync_api import Browser, Page, expect
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from tests.support.live_server import LiveService, free_port, live_service
from tests.viewer.browser import hide_software_notice, wait_connected

pytestmark = pytest.mark.browser

README = Path(__file__).resolve().parents[2] / "README.md"
RUN_TIMEOUT_MS = 180_000


def readme_locations() -> str:
    """The nginx block that follows `<!-- nginx-test -->` in the README."""
    text = README.read_text()
    found = re.search(r"<!-- nginx-test -->\n```nginx\n(.*?)\n```", text, re.DOTALL)
    if found is None:
        raise AssertionError("README.md has no ```nginx block after <!-- nginx-test -->")
    return found.group(1)


def nginx_binary() -> str:
    found = shutil.which("nginx") or ("/usr/sbin/nginx" if Path("/usr/sbin/nginx").exists() else None)
    if found is None:
        pytest.fail("nginx is not installed: apt-get install nginx (scripts/test.sh does)")
    return found


@dataclass
class Proxy:
    url: str  # http://127.0.0.1:PORT/ilcrc/
    service: LiveService
    error_log: Path


def _nginx_conf(folder: Path, port: int, service: LiveService) -> str:
    locations = readme_locations()
    assert "127.0.0.1:8000" in locations and "127.0.0.1:8080/" in locations, locations
    locations = locations.replace("127.0.0.1:8000", f"127.0.0.1:{service.port}")
    locations = locations.replace("127.0.0.1:8080", f"127.0.0.1:{service.viewer_port}")
    temp = " ".join(
        f"{kind}_temp_path {folder / kind};" for kind in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi")
    )
    user = "user root;" if os.geteuid() == 0 else ""  # as root, nginx's workers would otherwise drop to nobody
    return f"""
{user}
daemon off; worker_processes 1; pid {folder / "nginx.pid"}; error_log {folder / "error.log"} info;
events {{ worker_connections 128; }}
http {{
    access_log {folder / "access.log"};
    {temp}
    server {{
        listen 127.0.0.1:{port};
        server_name localhost;
        {locations}
    }}
}}
"""


@pytest.fixture(scope="module")
def proxy(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Proxy]:
    binary = nginx_binary()
    folder = tmp_path_factory.mktemp("nginx")
    port = free_port()
    env = {"ILCRC_ROOT_PATH": "/ilcrc", "ILCRC_VIEWER_URL": f"http://127.0.0.1:{port}/ilcrc/view/"}
    with live_service(folder / "service", workers=1, env=env) as service:
        conf = folder / "nginx.conf"
        conf.write_text(_nginx_conf(folder, port, service))
        log = (folder / "nginx.out").open("wb")
        nginx = subprocess.Popen(
            [binary, "-c", str(conf), "-p", str(folder), "-e", str(folder / "error.log")],
            stdout=log,
            stderr=subprocess.STDOUT,
        )
        url = f"http://127.0.0.1:{port}/ilcrc/"
        try:
            deadline = time.monotonic() + 30
            while True:
                assert nginx.poll() is None, (folder / "nginx.out").read_text() + (folder / "error.log").read_text()
                try:
                    if httpx.get(f"{url}api/health", timeout=2).status_code == 200:
                        break
                except httpx.TransportError:
                    pass
                assert time.monotonic() < deadline, (
                    f"nginx did not proxy /ilcrc/api/health within 30 s: {conf.read_text()}"
                )
                time.sleep(0.1)
            yield Proxy(url, service, folder / "error.log")
        finally:
            nginx.terminate()
            nginx.wait(timeout=10)
            log.close()


def stream_through_nginx(proxy: Proxy, page: Page, *, design: int) -> None:
    """A trial streamed into a measured run of `design` reaches the dashboard while the run's event stream stays
    open: nginx passes the events as they come (a buffered stream would deliver them only when it closes).

    A measured run, not a simulated one: its trials come when this test sends them, after the dashboard opened
    its stream; a short simulated run can end before that on a busy machine."""
    opened = httpx.post(f"{proxy.url}api/runs/{design}/measured", json={"trials": 2}, timeout=30)
    assert opened.status_code == 201, opened.text
    measured = opened.json()["id"]
    stream = f"{proxy.url}api/runs/{measured}/events"
    # loaded afresh, the dashboard lists the running run and follows it (an open dashboard with no active run of
    # its own does not poll, so it would not hear of it)
    try:
        with page.expect_response(lambda answer: answer.url == stream):
            page.goto(proxy.url)
    except PlaywrightTimeout:
        raise AssertionError(f"no answer to {stream} (a buffering proxy holds it)") from None
    simulated = httpx.get(f"{proxy.url}api/runs/{design}/trials/1", timeout=30).json()["axes"]
    axes = {
        axis: {key: base64.b64encode(np.asarray(x[key], dtype="<f8").T.tobytes()).decode() for key in ("y", "u")}
        for axis, x in simulated.items()
    }
    sent = httpx.put(f"{proxy.url}api/runs/{measured}/measured/trials/1", json={"axes": axes}, timeout=30)
    assert sent.status_code == 200, sent.text
    progress = page.locator(f'#runs-table tbody tr[data-id="{measured}"] .progress')
    expect(progress).to_have_attribute("data-events", "1")  # one of its 2 trials: the stream is still open
    expect(progress).to_have_attribute("data-status", "running")
    ended = httpx.post(f"{proxy.url}api/runs/{measured}/measured/finish", json={"ended": "the test"}, timeout=30)
    assert ended.status_code == 200, ended.text
    expect(progress).to_have_attribute("data-status", "done")


def test_the_dashboard_a_run_and_its_3d_view_through_nginx_at_a_path(proxy: Proxy, browser: Browser):
    origin = proxy.url.split("/ilcrc/")[0]
    outside: list[str] = []  # requests that left the proxy's /ilcrc/ (an absolute path in the dashboard)
    errors: list[str] = []  # the page's errors and failed answers (429 is the busy answer the dashboard retries)
    context = browser.new_context(viewport={"width": 1280, "height": 800})
    hide_software_notice(context)
    page: Page = context.new_page()
    page.set_default_timeout(30_000)
    page.on("request", lambda r: outside.append(r.url) if r.url.startswith(origin) and "/ilcrc/" not in r.url else None)
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    page.on(  # failed loads are checked by their answers, below: the console does not say which failed
        "console",
        lambda msg: (
            errors.append(msg.text)
            if msg.type == "error" and origin in str(msg.location) and "Failed to load resource" not in msg.text
            else None
        ),
    )
    page.on(
        "response",
        lambda r: (
            errors.append(f"{r.request.method} {r.url} -> {r.status}")
            if r.url.startswith(origin) and r.status >= 400 and r.status != 429
            else None
        ),
    )
    page.goto(proxy.url)
    expect(page.locator("#health")).to_contain_text("connected")
    page.fill("#f-name", "through nginx")
    page.fill("#f-trials", "3")
    with page.expect_response(lambda r: r.url == f"{proxy.url}api/runs" and r.request.method == "POST") as posted:
        page.click("#launch-btn")
    assert posted.value.status == 202, posted.value.text()
    run_id = posted.value.json()["id"]
    progress = page.locator(f'#runs-table tbody tr[data-id="{run_id}"] .progress')
    expect(progress).to_have_attribute("data-status", "done", timeout=RUN_TIMEOUT_MS)
    stream_through_nginx(proxy, page, design=run_id)

    page.goto(f"{proxy.url}?view=run&run={run_id}&trial=3&3d=1")  # 3d=1: the detail's 3D view at once
    view = page.locator("#viewer-3d iframe")
    expect(view).to_have_attribute("src", re.compile(rf"^{re.escape(proxy.url)}view/\?websocket="), timeout=30_000)
    wait_connected(view.content_frame)  # the view's websocket came through nginx, and its origin was accepted
    context.close()
    assert not outside, f"requests outside /ilcrc/: {outside}"
    assert not errors, errors
    assert "refused a websocket" not in proxy.service.log()


def test_nginx_redirects_the_bare_path_and_the_api_answers_under_it(proxy: Proxy):
    bare = httpx.get(proxy.url.rstrip("/"), timeout=10)
    assert bare.status_code in (301, 307) and bare.headers["location"].endswith("/ilcrc/"), bare.headers
    docs = httpx.get(f"{proxy.url}docs", timeout=10)
    assert docs.status_code == 200 and "/ilcrc/openapi.json" in docs.text
    assert httpx.get(f"{proxy.url}openapi.json", timeout=10).json()["servers"] == [{"url": "/ilcrc"}]
    assert httpx.get(f"{proxy.url}api/ready", timeout=10).json()["status"] == "ready"
