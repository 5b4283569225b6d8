"""The dashboard in Debian's Chromium against a real `ilcrc serve`: launch, watch, compare, edit, inspect."""

from __future__ import annotations

import re
import time
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.support.live_server import LiveService

pytestmark = pytest.mark.browser

FINAL = {"done", "failed", "cancelled"}
RUN_TIMEOUT_MS = 180_000


def open_dashboard(page: Page, service: LiveService, query: str = "") -> None:
    page.goto(f"{service.url}/{query}")
    expect(page.locator("#health")).to_contain_text("connected", timeout=30_000)  # a loaded machine: seconds


def wait_finished(api: httpx.Client, ids: list[int], timeout_s: float = RUN_TIMEOUT_MS / 1000) -> list[dict]:
    """The runs `ids` once each has finished (asked every 0.1 s), or as they are after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while True:
        runs = [api.get(f"/runs/{i}").json() for i in ids]
        if all(r["status"] in FINAL for r in runs) or time.monotonic() > deadline:
            return runs
        time.sleep(0.1)


def newest_id(api: httpx.Client) -> int:
    """The id of the newest run in the store (0 if none): runs launched after this have larger ids, so a test
    finds the runs it launched among those of the modules that share its service."""
    newest = api.get("/runs", params={"sort": "-created_at", "limit": 1}).json()["data"]
    return newest[0]["id"] if newest else 0


def launched_since(api: httpx.Client, since: int, **filters: object) -> list[dict]:
    """The runs matching `filters` (a tag) with ids above `since`."""
    runs = api.get("/runs", params={**filters, "limit": 500}).json()["data"]
    return [run for run in runs if run["id"] > since]


def submit(api: httpx.Client, name: str, **spec: object) -> dict:
    body = {
        "spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 20, **spec},
        "name": name,
    }
    res = api.post("/runs", json=body)
    assert res.status_code == 202, res.text
    return wait_finished(api, [res.json()["id"]])[0]


def flatten(spec: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in spec.items():
        path = f"{prefix}{key}"
        out |= flatten(value, f"{path}.") if isinstance(value, dict) else {path: value}
    return out


def differing_settings(specs: list[dict]) -> list[str]:
    flat = [flatten(s) for s in specs]
    keys = set().union(*flat)
    return sorted(k for k in keys if len({repr(f.get(k)) for f in flat}) > 1)


def row(page: Page, run_id: int):
    return page.locator(f'#runs-table tbody tr[data-id="{run_id}"]')


def compare_plot(page: Page) -> dict:
    return page.evaluate("""() => { const p = document.getElementById('compare-mse');
        return {names: p.data.map(t => t.name), points: p.data.map(t => t.y.length), scale: p.layout.yaxis.type,
                title: p.layout.title.text}; }""")


def test_launch_from_the_form_and_watch_the_progress_bar_reach_the_end(page: Page, service, api, artifacts: Path):
    open_dashboard(page, service)
    expect(page.locator("#variant-line")).to_contain_text("Fig. 15")
    page.fill("#f-name", "from the form")
    page.press("#f-name", "Enter")  # the keyboard submits the form
    created = page.locator("#runs-table tbody tr", has=page.get_by_role("button", name="from the form"))
    progress = created.locator(".progress")
    expect(progress).to_have_attribute("data-status", "done", timeout=RUN_TIMEOUT_MS)
    # its trials may all end before the dashboard's event stream opens (a default run computes in 0.06 s): that the
    # stream brings each trial is checked with a measured run, whose trials the test sends (test_measured.py)
    assert progress.get_attribute("data-trial") == progress.get_attribute("data-trials") == "200"
    bar = created.locator("progress")
    assert bar.evaluate("b => [b.value, b.max]") == [200, 200]
    run = api.get(f"/runs/{created.get_attribute('data-id')}").json()
    final = created.locator("td.col-final_mse")  # with the digits that rank the runs shown, the full value on hover
    expect(final).to_have_attribute("title", re.compile(r"\d"))
    assert float(final.get_attribute("title")) == run["summary"]["final_mse"]
    assert float(final.text_content()) == pytest.approx(run["summary"]["final_mse"], rel=5e-3)
    page.locator(".launch").evaluate("panel => { panel.scrollTop = 0; }")
    page.screenshot(path=str(artifacts / "dashboard-launch.png"))


def test_a_bad_weight_shows_the_services_message_beside_the_field(page: Page, service, watch):
    watch.allowed.add(("POST", "/api/runs", 422))
    watch.allowed.add(("POST", "/api/designs/preview", 422))  # the launch preview names the bad field too
    open_dashboard(page, service)
    page.fill("#f-weights-q1", "-1")
    page.fill("#f-trials", "5000")
    page.click("#launch-btn")
    expect(page.locator("#err-weights-q1")).to_contain_text("greater than 0")
    expect(page.locator("#err-trials")).to_contain_text("1000")
    expect(page.locator("#f-weights-q1")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#f-weights-q1")).to_be_focused()
    page.fill("#f-weights-q1", "0.5")
    page.fill("#f-trials", "5")
    page.click("#launch-btn")
    expect(page.locator("#err-weights-q1")).to_be_empty()
    expect(page.locator("#toast")).to_contain_text("Launched run")


def test_rename_tag_clone_and_delete(page: Page, service, api):
    run = submit(
        api,
        "to edit",
        scheme={"mode": "ilc", "models": 1, "error_path": "previous"},
        weights={"q1": 0.5, "q2": 1.0, "r": 2.0},
    )
    other = submit(api, "bystander")
    open_dashboard(page, service)
    target = row(page, run["id"])

    target.get_by_role("button", name="Edit", exact=True).click()
    page.fill("#edit-name", "renamed")
    page.fill("#edit-tags", "mine, keep")
    page.fill("#edit-notes", "q1 halved")
    page.press("#edit-tags", "Enter")  # the keyboard saves the dialog
    expect(target.locator("td.name")).to_contain_text("renamed")
    expect(target.locator(".tag")).to_have_text(["mine", "keep"])
    stored = api.get(f"/runs/{run['id']}").json()
    assert (stored["name"], stored["tags"], stored["notes"]) == ("renamed", ["mine", "keep"], "q1 halved")

    page.select_option("#filter-tag", "mine")
    expect(page.locator("#runs-table tbody tr")).to_have_count(1)
    page.select_option("#filter-tag", "")
    expect(row(page, other["id"])).to_be_visible()

    target.get_by_role("button", name="Clone", exact=True).click()
    expect(page.locator("#f-name")).to_have_value("renamed (clone)")
    expect(page.locator("#f-weights-q1")).to_have_value("0.5")
    expect(page.locator("#f-weights-r")).to_have_value("2")
    expect(page.locator("#f-models-1")).to_be_checked()
    expect(page.locator("#f-error_path-previous")).to_be_checked()
    page.click("#launch-btn")
    clone = page.locator("#runs-table tbody tr", has=page.get_by_role("button", name="renamed (clone)"))
    expect(clone).to_have_count(1)
    spec = api.get(f"/runs/{clone.get_attribute('data-id')}").json()["spec"]
    assert spec["weights"] == {"q1": 0.5, "q2": 1.0, "r": 2.0}
    assert spec["scheme"] == {"mode": "ilc", "models": 1, "error_path": "previous"}

    target.get_by_role("button", name="Delete").click()
    expect(page.locator("#confirm-dialog")).to_be_visible()
    page.get_by_role("button", name="Keep it").click()
    expect(target).to_be_visible()
    target.get_by_role("button", name="Delete").click()
    page.click("#confirm-ok")
    expect(target).to_have_count(0)
    assert api.get(f"/runs/{run['id']}").status_code == 404


@pytest.mark.slow
def test_paper_set_compare_ilc_vs_rc_and_reload_the_bookmark(page: Page, service, api, artifacts: Path):
    before = newest_id(api)
    open_dashboard(page, service)
    page.click("#paper-btn")
    expect(page).to_have_url(
        re.compile(r"view=compare.*preset=ilc-rc"), timeout=60_000
    )  # seven launches, then the preset
    chips = page.locator("#compare-chips .chip")
    expect(chips).to_have_count(6)  # three ILC/RC pairs; ILC with one model and previous error has no RC twin
    launched = launched_since(api, before, tag="paper")
    assert len(launched) == 7
    runs = wait_finished(api, [r["id"] for r in launched])
    assert [r["status"] for r in runs] == ["done"] * 7

    page.wait_for_function(
        """() => { const p = document.getElementById('compare-mse');
        return p.data && p.data.length === 6 && p.data.every(t => t.y.length === 200); }""",
        timeout=60_000,
    )
    plot = compare_plot(page)
    assert plot["scale"] == "log"
    assert sorted(n.split(" ")[-1].split("-")[0] for n in plot["names"]) == ["ilc"] * 3 + ["rc"] * 3
    shown = {r["id"]: r for r in runs if f"#{r['id']} {r['name']}" in plot["names"]}
    differ = [th.get_attribute("data-key") for th in page.locator("#compare-params th.diff").all()]  # the wire names
    assert sorted(differ) == differing_settings([r["spec"] for r in shown.values()])
    assert {"scheme.mode", "scheme.models", "scheme.error_path"} <= set(differ)
    expect(page.locator("#compare-params thead th.run")).to_have_count(6)  # one column per run

    page.locator("label.seg", has=page.locator('input[name="axis"][value="y"]')).click()
    expect(page).to_have_url(re.compile(r"axis=y"))
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('axis Y')")
    page.screenshot(path=str(artifacts / "dashboard-compare.png"))

    bookmark = page.url
    before = compare_plot(page)
    page.goto("about:blank")
    page.goto(bookmark)
    page.wait_for_function("() => document.getElementById('compare-mse')?.data?.length === 6")
    assert compare_plot(page) == before
    expect(page.locator('input[name="axis"][value="y"]')).to_be_checked()
    expect(page.locator('button[data-preset="ilc-rc"]')).to_have_attribute("aria-pressed", "true")

    page.click('button[data-preset="paper"]')
    page.wait_for_function("() => document.getElementById('compare-mse')?.data?.length === 7")
    page.locator("label.seg", has=page.locator('input[name="scale"][value="linear"]')).click()
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.yaxis?.type === 'linear'")
    expect(page).to_have_url(re.compile(r"scale=linear"))


def test_run_detail_shows_any_trial_the_analysis_and_the_3d_view(page: Page, service, api, artifacts: Path):
    run = submit(api, "detail", trials=30)
    open_dashboard(page, service)
    row(page, run["id"]).get_by_role("button", name="detail", exact=True).click()
    expect(page).to_have_url(re.compile(rf"view=run.*run={run['id']}"))
    expect(page.locator("#trial-text")).to_contain_text("30 of 30")
    # the 3D view is loaded only when asked for (it takes a core while it plays), and then at the trial shown
    frame = page.locator("#viewer-3d iframe")
    # the view's side is test_view3d.py's: here it stays unloaded (in software WebGL a playing view takes about
    # 1.9 cores, which the tests running beside this one would wait for)
    page.route(f"http://127.0.0.1:{service.viewer_port}/**", lambda route: route.abort())
    expect(page.locator("#viewer-show")).to_be_visible()
    expect(frame).to_have_count(0)
    page.click("#viewer-show")
    expect(page).to_have_url(re.compile(r"3d=1"))
    # the view is loaded once, at the run's last trial
    expect(frame).to_have_attribute("src", re.compile(rf"run%2F{run['id']}%2Ftrial%2F30"))
    slider = page.locator("#trial-slider")
    slider.focus()
    page.keyboard.press("Home")
    expect(page.locator("#trial-text")).to_contain_text("1 of 30")
    page.keyboard.press("ArrowRight")
    expect(page).to_have_url(re.compile(r"trial=2"))
    page.wait_for_function(
        "() => document.getElementById('detail-tracking')?.layout?.title?.text?.startsWith('Trial 2')"
    )
    for plot in ("detail-error", "detail-input", "detail-mse"):
        assert page.evaluate(f"document.getElementById('{plot}').data.length") > 0
    # ... and not reloaded for trial 2 (the page moves an open view through the service: test_view3d.py)
    expect(frame).to_have_attribute("src", re.compile(rf"run%2F{run['id']}%2Ftrial%2F30"))

    page.wait_for_selector("#analysis-eigs .main-svg", timeout=120_000)
    eigs = page.evaluate("document.getElementById('analysis-eigs').data.map(t => t.x.length)")
    assert eigs[1] > 200  # the closed loop of two internal models and the plant
    expect(page.locator("#detail-analysis .fact").first).to_contain_text("spectral radius")
    # ILC's input on the last sample, which no error sees, against the rig's saturation (issue 27)
    page.wait_for_function(
        "() => /last sample, which no error sees: X [0-9.]+.*rig saturation ±10/"
        ".test(document.getElementById('detail-input')?.layout?.title?.text || '')"
    )
    page.screenshot(path=str(artifacts / "dashboard-run-detail.png"))
    page.locator("#detail-analysis").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "dashboard-run-analysis.png"))


LONG_RUN = {"scheme": {"mode": "rc", "models": 2, "error_path": "current"}, "trials": 1000, "samples": 1000}
"""N = 1000 samples makes the design take far longer than a click (N = 200 runs 1000 trials in seconds)."""


def test_cancel_a_running_run_and_export_a_finished_one(page: Page, service, api):
    done = submit(api, "exported", trials=5)
    long = api.post("/runs", json={"spec": LONG_RUN, "name": "too long"}).json()
    open_dashboard(page, service)
    row(page, long["id"]).get_by_role("button", name="Cancel", exact=True).click()
    expect(row(page, long["id"]).locator(".progress")).to_have_attribute("data-status", "cancelled", timeout=30_000)
    assert api.get(f"/runs/{long['id']}").json()["status"] == "cancelled"

    row(page, done["id"]).get_by_label(f"export run {done['id']}").click()
    with page.expect_download() as download:
        row(page, done["id"]).get_by_role("link", name="CSV").click()
    assert download.value.suggested_filename == f"run-{done['id']}.csv"
    lines = Path(download.value.path()).read_text().splitlines()
    assert lines[0].startswith("trial,mse,effort") and len(lines) == 6


def test_an_idle_dashboard_lists_a_run_launched_elsewhere(page: Page, service, api):
    # every run the page lists has finished, so only its idle poll (every 5 s) can bring a run a script launched
    wait_finished(api, [run["id"] for run in api.get("/runs", params={"limit": 500}).json()["data"]])
    open_dashboard(page, service)
    page.evaluate("() => { window.sameDocument = true; }")
    done = submit(api, "launched by a script", trials=5)
    expect(row(page, done["id"]).locator(".progress")).to_have_attribute("data-status", "done", timeout=30_000)
    assert page.evaluate("() => window.sameDocument === true"), "the page was reloaded"
    assert row_ids(page)[0] == str(done["id"])


def row_ids(page: Page) -> list[str]:
    return page.locator("#runs-table tbody tr").evaluate_all("rs => rs.map(r => r.dataset.id)")


RECORD_POINTS_JS = """window.seenPoints = [];
setInterval(() => { const n = document.getElementById('compare-mse')?.data?.[0]?.y?.length ?? 0;
  if (window.seenPoints.at(-1) !== n) window.seenPoints.push(n); }, 50);"""
"""Records, from the page's first script on, each number of points the MSE curve showed: what a user watching saw
(the page records it itself, so a fast run cannot slip between two looks of the test)."""


def test_compare_curve_grows_live_from_the_progress_events(page: Page, service, api, artifacts: Path):
    # the run waits in the queue behind runs that hold every worker until the page watches it: then they are
    # cancelled, and its trials stream to a page that is already listening (N = 500: a few seconds of design,
    # then 1000 trials stream for a few more)
    workers = api.get("/schemes").json()["server_limits"]["workers"]
    holding = [api.post("/runs", json={"spec": LONG_RUN, "name": "holds a worker"}).json() for _ in range(workers)]
    page.add_init_script(script=RECORD_POINTS_JS)
    run = api.post(
        "/runs",
        json={
            "spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 1000, "samples": 500},
            "name": "live curve",
        },
    ).json()
    open_dashboard(page, service, f"?view=compare&runs={run['id']}")
    expect(page.locator("#preset-note")).to_contain_text("1 of 1 runs still going: MSE curves grow live")
    assert api.get(f"/runs/{run['id']}").json()["status"] == "queued"
    for other in holding:
        assert api.post(f"/runs/{other['id']}/cancel").status_code == 200
    expect(row(page, run["id"]).locator(".progress")).to_have_attribute("title", re.compile(r"latest MSE \d"))
    page.screenshot(path=str(artifacts / "dashboard-compare-live.png"))

    assert wait_finished(api, [run["id"]])[0]["status"] == "done"
    stored = api.get(f"/runs/{run['id']}/metrics").json()["mse"]
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.[0]?.y?.length === 1000")
    # fewer than 1000 points can only come from the SSE series (/metrics has all or nothing), and it grew
    seen = page.evaluate("() => window.seenPoints")
    assert len([n for n in seen if 0 < n < 1000]) >= 2, f"the curve went {seen}: it did not grow live"
    plot = page.evaluate("() => { const t = document.getElementById('compare-mse').data[0]; return {x: t.x, y: t.y}; }")
    assert plot["x"] == list(range(1, 1001))
    assert plot["y"] == pytest.approx(stored)
    expect(page.locator("#preset-note")).to_be_empty()
