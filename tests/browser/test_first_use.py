"""Issue 15, a first-time user's findings, at 1024×768 in Debian's Chromium against a real `ilcrc serve`: no
plot offers to upload its data, "What differs" names every differing setting and ranks only comparable runs,
errors appear beside their field and in view, Back stays in the app, and the tables fit (at 1440×900 too)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import open_dashboard, row, wait_finished
from tests.support.live_server import LiveService
from tests.support.viewports import SIZE_IDS as SIZE_IDS  # re-exported for the modules that import them from here
from tests.support.viewports import SIZES as SIZES
from tests.support.viewports import at_both_sizes, at_narrow, size_of

pytestmark = pytest.mark.browser

ILC = {"mode": "ilc", "models": 2, "error_path": "current"}


@pytest.fixture(scope="module")
def client(service: LiveService) -> Iterator[httpx.Client]:
    headers = {"X-Requested-With": "ilcrc"}  # what the dashboard's own requests carry
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=headers) as c:
        yield c


def launch(client: httpx.Client, name: str, tags: tuple[str, ...] = (), **spec: object) -> int:
    res = client.post("/runs", json={"spec": {"scheme": ILC, "trials": 5, **spec}, "name": name, "tags": list(tags)})
    assert res.status_code == 202, res.text
    return res.json()["id"]


@pytest.fixture(scope="module")
def pair(client: httpx.Client) -> dict[str, dict]:
    """The issue's pair: a noisy run of the Y axis only beside a run of all three axes."""
    ids = [
        launch(client, "y only, noisy", axes={"y": {}}, noise={"std": 0.001, "seed": 3}),
        launch(client, "three axes"),
    ]
    y_only, three = wait_finished(client, ids)
    assert y_only["status"] == three["status"] == "done"
    return {"y": y_only, "xyz": three}


@pytest.fixture(scope="module")
def seven(client: httpx.Client) -> list[dict]:
    """The seven variants of the paper with their default weights, five trials each, tagged "paper"."""
    variants = client.get("/schemes").json()["variants"]
    ids = [
        launch(
            client,
            f"fig{v['figure']} {v['key']}",
            tags=("paper",),  # the set the presets ask for
            scheme=v["scheme"],
            weights=v["weights"],
            observer=v["observer"],
        )
        for v in variants
    ]
    runs = wait_finished(client, ids)
    assert [r["status"] for r in runs] == ["done"] * 7
    return runs


def fits(page: Page, selector: str) -> bool:
    """Whether the element shows all its content without a horizontal scroll bar."""
    return page.locator(selector).evaluate("e => e.scrollWidth <= e.clientWidth + 1")


# ---- 1: no plot offers to upload its data ----

PLOT_CONFIG_JS = """() => [...document.querySelectorAll('.js-plotly-plot')].map(gd => ({
    id: gd.id, logo: gd._context.displaylogo, cloud: gd._context.showSendToCloud,
    server: gd._context.plotlyServerURL || '',
    buttons: [...gd.querySelectorAll('.modebar-btn')].map(b => b.dataset.title || b.getAttribute('data-title') || ''),
    links: [...gd.querySelectorAll('.modebar a[href]')].map(a => a.href)}))"""


def assert_no_upload(page: Page, expected: set[str]) -> None:
    for plot in expected:  # the modebar is drawn on hover
        page.locator(f"#{plot}").hover()
        expect(page.locator(f"#{plot} .modebar-btn").first).to_be_attached()
    plots = {p["id"]: p for p in page.evaluate(PLOT_CONFIG_JS)}
    assert expected <= set(plots)
    for p in plots.values():
        assert not any("share" in b.lower() or "cloud" in b.lower() for b in p["buttons"]), p
        assert p["links"] == [] and p["logo"] is False and p["cloud"] is False and p["server"] == "", p


@at_narrow
def test_no_plot_offers_to_upload_its_data_to_a_third_party(page: Page, service, pair):
    three = pair["xyz"]["id"]
    open_dashboard(page, service, f"?view=compare&runs={three}")
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 1")
    assert_no_upload(page, {"compare-mse", "compare-effort"})
    open_dashboard(page, service, f"?view=run&run={three}")
    page.wait_for_selector("#analysis-h .main-svg", timeout=120_000)
    assert_no_upload(
        page, {"detail-tracking", "detail-error", "detail-input", "detail-mse", "analysis-eigs", "analysis-h"}
    )


# ---- 2: "What differs" tells the truth ----


@at_narrow
def test_what_differs_names_every_setting_and_ranks_only_comparable_runs(page: Page, service, pair, artifacts: Path):
    y_only, three = pair["y"]["id"], pair["xyz"]["id"]
    open_dashboard(page, service)
    expect(page.locator("#runs-table thead th[data-key=axes]")).to_contain_text("Axes")
    expect(row(page, y_only).locator("td.axes")).to_have_text("Y")
    expect(row(page, three).locator("td.axes")).to_have_text("X Y Z")

    open_dashboard(page, service, f"?view=compare&runs={y_only},{three}")
    page.wait_for_function("() => document.getElementById('compare-mse')?.data?.length === 2")
    settings = page.locator("#compare-params th.diff")
    expect(settings.first).to_be_visible()
    keys = [s.get_attribute("data-key") for s in settings.all()]
    assert sorted(keys) == ["axes", "condition", "noise.seed", "noise.std"]  # the condition: 1000 µm of noise
    for s in settings.all():  # readable labels, the wire name on hover
        assert s.get_attribute("title") == s.get_attribute("data-key")
    expect(page.locator('#compare-params th.diff[data-key="noise.std"]')).to_contain_text("Noise σ")
    expect(page.locator('#compare-params th.diff[data-key="axes"]')).to_contain_text("Axes")
    expect(page.locator('#compare-params td[data-key="axes"]')).to_have_text(["Y", "X Y Z"])
    # the overall MSEs cover different axes: nothing is ranked, and the table says why
    expect(page.locator("#compare-params .best")).to_have_count(0)
    expect(page.locator("#compare-params .help")).to_contain_text("different axes")
    expect(page.locator("#compare-params .help")).to_contain_text("the 4 settings that differ")
    expect(page.locator('#compare-params td[data-key="condition"]')).to_have_text(["noise 1000 µm", "design model"])

    # on axis Y both runs are comparable; on axis X the Y-only run is marked absent, not dropped
    page.locator("label.seg", has=page.locator('input[name="axis"][value="y"]')).click()
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('axis Y')")
    expect(page.locator("#compare-params .best")).to_have_count(1)
    page.locator("label.seg", has=page.locator('input[name="axis"][value="x"]')).click()
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('axis X')")
    assert page.evaluate("document.getElementById('compare-mse').data.length") == 1
    notes = page.evaluate("(document.getElementById('compare-mse').layout.annotations || []).map(a => a.text)")
    assert any(f"#{y_only}" in n and "no X axis" in n for n in notes), notes
    chip = page.locator("#compare-chips .chip", has_text=f"#{y_only} ")
    expect(chip).to_contain_text("no X axis")
    expect(page.locator(f'#compare-params td[data-run="{y_only}"].absent').first).to_contain_text("no X axis")
    page.screenshot(path=str(artifacts / f"first-use-compare-pair-{size_of(page)}.png"))


# ---- 3: errors in sight ----


@at_narrow  # the shorter window: the field is likelier out of view
def test_a_field_error_lands_beside_its_field_in_view_and_focused(page: Page, service, watch):
    watch.allowed.add(("POST", "/api/runs", 422))
    watch.allowed.add(("POST", "/api/designs/preview", 422))  # the launch preview names the bad field too
    open_dashboard(page, service)
    for box in page.locator('input[name="axes"]').all():
        box.uncheck()
    page.locator(".launch").evaluate("panel => { panel.scrollTop = 0; }")
    page.click("#launch-btn")
    error = page.locator("#err-axes")
    expect(error).to_contain_text("give at least one of x, y, z")
    expect(error).not_to_contain_text("Value error")
    expect(error).to_be_in_viewport()
    assert page.evaluate("document.activeElement.name") == "axes"
    expect(page.locator("#form-error")).to_be_empty()
    page.locator('input[name="axes"][value="y"]').check()
    page.fill("#f-trials", "3")
    page.click("#launch-btn")
    expect(page.locator("#toast")).to_contain_text("Launched run")
    expect(error).to_be_empty()


@at_narrow  # the shorter window: the message is likelier out of view
def test_an_error_no_field_names_shows_at_the_top_of_the_panel_in_view(page: Page, service, client, watch):
    watch.allowed.add(("POST", "/api/runs", 422))
    watch.allowed.add(("POST", "/api/designs/preview", 422))  # the launch preview names the bad field too
    # a Y axis with its own 150-sample reference: adding the X axis (200 samples) is refused for the spec's
    # `reference`, which the panel does not show
    reference = [0.05 * math.sin(math.pi * i / 150) ** 2 for i in range(150)]
    run = launch(client, "short reference", trials=3, axes={"y": {"reference": reference}})
    open_dashboard(page, service)
    row(page, run).get_by_role("button", name="Clone", exact=True).click()
    page.locator('input[name="axes"][value="x"]').check()
    page.locator(".launch").evaluate("panel => { panel.scrollTop = panel.scrollHeight; }")
    page.click("#launch-btn")
    error = page.locator("#form-error")
    expect(error).to_contain_text("same number of samples")
    expect(error).to_be_in_viewport()
    expect(error).to_be_focused()
    assert page.evaluate("""() => document.getElementById('form-error')
        .compareDocumentPosition(document.querySelector('#launch-form fieldset')) & Node.DOCUMENT_POSITION_FOLLOWING""")


# ---- 4: Back stays in the app ----


@at_narrow
def test_back_and_forward_walk_the_views(page: Page, service, pair):
    three = pair["xyz"]["id"]
    open_dashboard(page, service)
    page.click("#tab-compare")
    expect(page).to_have_url(re.compile(r"view=compare"))
    page.click("#tab-runs")
    row(page, three).get_by_role("button", name="three axes", exact=True).click()
    expect(page).to_have_url(re.compile(rf"view=run.*run={three}"))
    expect(page.locator("#trial-text")).to_contain_text("5 of 5")
    # the analysis pool designs one spec at a time: a design left running would refuse the next test's (429)
    page.wait_for_selector("#analysis-h .main-svg", timeout=120_000)

    page.go_back()
    expect(page).to_have_url(re.compile(r"view=runs"))
    expect(page.locator("#view-runs")).to_be_visible()
    expect(page.locator("#tab-runs")).to_have_attribute("aria-selected", "true")
    page.go_back()
    expect(page).to_have_url(re.compile(r"view=compare"))
    expect(page.locator("#view-compare")).to_be_visible()
    page.go_forward()
    page.go_forward()
    expect(page).to_have_url(re.compile(rf"view=run.*run={three}"))
    expect(page.locator("#view-run")).to_be_visible()
    expect(page.locator("#view-run h2")).to_contain_text(f"#{three} three axes")
    page.go_back()
    page.go_back()
    page.go_back()
    expect(page).to_have_url(re.compile(r"view=runs"))  # the first view, still in the app
    expect(page.locator("#view-runs")).to_be_visible()


# ---- 5: the tables fit at 1024 × 768 ----


@at_both_sizes
def test_the_launch_panel_collapses_and_the_tables_fit(page: Page, service, pair, seven, artifacts: Path):
    size = size_of(page)
    open_dashboard(page, service)
    expect(row(page, seven[-1]["id"])).to_be_visible()
    page.screenshot(path=str(artifacts / f"first-use-runs-{size}.png"))
    assert fits(page, "#view-runs .table-wrap"), "the runs table scrolls sideways"

    toggle = page.locator("#launch-toggle")
    expect(toggle).to_have_attribute("aria-expanded", "true")
    toggle.click()
    expect(toggle).to_have_attribute("aria-expanded", "false")
    expect(page.locator("#launch-form")).to_be_hidden()
    assert page.locator(".launch").bounding_box()["width"] < 60
    page.reload()  # remembered
    expect(page.locator("#launch-toggle")).to_have_attribute("aria-expanded", "false")
    page.screenshot(path=str(artifacts / f"first-use-runs-collapsed-{size}.png"))
    page.locator("#launch-toggle").click()
    expect(page.locator("#launch-form")).to_be_visible()

    ids = ",".join(str(r["id"]) for r in seven)
    open_dashboard(page, service, f"?view=compare&runs={ids}&preset=paper")
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 7")
    expect(page.locator("#compare-params th.diff").first).to_be_visible()
    page.screenshot(path=str(artifacts / f"first-use-compare-{size}.png"))
    assert fits(page, "#compare-params"), "What differs scrolls sideways"
    page.locator("#compare-params").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / f"first-use-compare-table-{size}.png"))
    page.click('button[data-preset="ilc-rc"]')
    expect(page.locator("#compare-pairs tbody tr")).to_have_count(3)
    assert fits(page, "#compare-pairs"), "the pair-by-pair table scrolls sideways"
    page.locator("#compare-pairs").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / f"first-use-compare-pairs-{size}.png"))

    open_dashboard(page, service, f"?view=run&run={pair['xyz']['id']}")
    page.wait_for_selector("#analysis-h .legend", timeout=120_000)
    page.screenshot(path=str(artifacts / f"first-use-run-detail-{size}.png"))
    page.locator("#detail-analysis").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / f"first-use-run-analysis-{size}.png"))
    for plot in ("analysis-h", "analysis-eigs", "detail-tracking", "detail-mse"):
        assert not legend_covers_plot(page, plot), f"the legend of {plot} covers its plot"
    assert fits(page, "#detail-analysis")


def legend_covers_plot(page: Page, plot: str) -> bool:
    return page.evaluate(
        """(id) => { const gd = document.getElementById(id), s = gd._fullLayout._size;
        const box = gd.getBoundingClientRect(), leg = gd.querySelector('.legend').getBoundingClientRect();
        const area = {l: box.left + s.l, t: box.top + s.t, r: box.left + s.l + s.w, b: box.top + s.t + s.h};
        const outside = leg.bottom > box.bottom + 1 || leg.right > box.right + 1;
        const apart = leg.right <= area.l || leg.left >= area.r || leg.bottom <= area.t || leg.top >= area.b;
        return outside || !apart; }""",
        plot,
    )


@pytest.mark.parametrize("page", [{"width": 800, "height": 700}], indirect=True, ids=["800x700"])
def test_at_800_px_the_runs_toolbar_wraps_inside_the_window(page: Page, service, pair, artifacts: Path):
    open_dashboard(page, service)
    expect(row(page, pair["y"]["id"])).to_be_visible()
    page.screenshot(path=str(artifacts / "first-use-runs-800x700.png"))
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
    assert fits(page, "#view-runs .toolbar")
    box = page.locator("#compare-selected").bounding_box()
    assert box["x"] + box["width"] <= 800


# ---- minors of the same issue ----


def test_runs_table_words_units_dates_exact_weights_and_a_safe_delete_dialog(page: Page, service, client):
    run = launch(client, "exact weights", weights={"q1": 631.0, "q2": 0.01, "r": 1.0})
    wait_finished(client, [run])
    open_dashboard(page, service)
    target = row(page, run)
    expect(target.locator("td.weights")).to_have_text("631/0.01/1")  # not 630
    created = client.get(f"/runs/{run}").json()["created_at"]
    date = page.evaluate(
        "(iso) => new Date(iso).toLocaleDateString([], {year: 'numeric', month: '2-digit', day: '2-digit'})", created
    )
    expect(target.locator("td.time")).to_contain_text(date)
    effort = page.locator("#runs-table thead th[data-key=mean_effort]")
    expect(effort).to_contain_text("mean u²")
    expect(effort).to_have_attribute("title", re.compile(r"^summary\.mean_effort: "))
    expect(page.locator("#runs-table thead th[data-key=final_mse]")).to_have_attribute(
        "title", re.compile(r"^summary\.final_mse")
    )

    target.get_by_role("button", name="Delete").click()
    expect(page.get_by_role("button", name="Keep it")).to_be_focused()
    page.keyboard.press("Enter")  # Enter keeps the run
    expect(page.locator("#confirm-dialog")).to_be_hidden()
    expect(target).to_be_visible()
    assert client.get(f"/runs/{run}").status_code == 200


def test_a_real_slowest_mode_reads_0_hz_not_the_solvers_round_off(page: Page, service, seven):
    # rc-2-current's slowest modes include a real one whose angle comes out as about 2.6e-45 Hz
    rc = next(r for r in seven if r["name"].endswith("rc-2-current"))
    open_dashboard(page, service, f"?view=run&run={rc['id']}")
    page.wait_for_selector("table.modes tbody tr", timeout=120_000)
    hz = page.locator("table.modes tbody tr td:nth-child(2)").all_inner_texts()
    assert "0" in hz, hz
    assert not any("e-" in h for h in hz), hz
