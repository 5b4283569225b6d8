"""The Sweeps tab in Debian's Chromium against a real `ilcrc serve`: a sweep started from the form fills
its heat map live, failed designs are hatched, the best point is marked, and a click opens its run."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.support.live_server import LiveService
from tests.support.studies import settled
from tests.support.viewports import at_both_sizes

pytestmark = pytest.mark.browser

SWEEP_TIMEOUT_S = 240.0


def _open(page: Page, service: LiveService, query: str = "?view=sweeps") -> None:
    page.goto(f"{service.url}/{query}")
    expect(page.locator("#health")).to_contain_text("connected")


def _traces(page: Page, plot: str) -> dict[str, int]:
    """{trace name: number of points} of a Plotly plot."""
    return page.evaluate(
        "id => Object.fromEntries(document.getElementById(id).data"
        "  .map(t => [t.name, t.x.filter(v => v !== null).length]))",
        plot,
    )


def test_a_sweep_from_the_form_fills_its_heat_map_and_front(page: Page, service: LiveService, api, artifacts: Path):
    _open(page, service)
    page.select_option("#sweep-scheme", "ilc-2-current")
    rows = page.locator(".sweep-fields tbody tr:not(.row-error)")
    for row, (lo, hi, n) in zip((rows.nth(0), rows.nth(1)), (("0.1", "1000", "4"), ("0.1", "10", "3")), strict=True):
        inputs = row.locator("input[type=number]")
        inputs.nth(0).fill(lo)
        inputs.nth(1).fill(hi)
        inputs.nth(2).fill(n)
    page.fill("#sweep-trials", "20")
    page.fill("#sweep-name", "form q1 x r")
    page.click("#sweep-start")
    expect(page.locator("#toast")).to_contain_text("12 points")
    expect(page).to_have_url(re.compile(r"sweep=\d+"))
    sweep_id = int(page.url.split("sweep=")[1].split("&")[0])
    sweep = settled(api, f"/sweeps/{sweep_id}", SWEEP_TIMEOUT_S)
    assert sweep["name"] == "form q1 x r" and sweep["fields"] == ["weights.q1", "weights.r"]
    expect(page.locator("#sweep-summary")).to_contain_text("done · 12/12 points")
    heat = _traces(page, "sweep-heat")
    assert heat["final MSE"] == 12 and heat["best"] == 1
    assert page.evaluate("() => document.getElementById('sweep-heat').layout.xaxis.type") == "log"
    front = _traces(page, "sweep-front")
    assert front["points"] == 12 and 1 <= front["Pareto front"] <= 12
    lowest_on_front = page.evaluate(
        "() => Math.min(...document.getElementById('sweep-front').data.find(t => t.name === 'Pareto front').y)"
    )
    assert lowest_on_front == sweep["best"]["final_mse"]  # the lowest MSE is always on the front
    # q1 over four decades changes the MSE by more than 5 %: its spread is said, and it is not called flat
    expect(page.locator("#sweep-verdict")).to_contain_text("spread ")
    expect(page.locator("#sweep-verdict")).not_to_contain_text("flat")
    page.screenshot(path=str(artifacts / "dashboard-sweeps.png"), full_page=True)


def test_failed_designs_are_hatched_and_the_best_point_opens_its_run(page: Page, service: LiveService, api):
    body = {
        "spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 20},
        "grid": {
            "weights.q1": [0.1, 10.0, 1e300],  # 1e300: no Riccati solution, the design fails
            "weights.r": {"log": [0.1, 10], "points": 2},
            "weights.q2": [0.01, 1.0],
        },
        "name": "with failures",
    }
    created = api.post("/sweeps", json=body)
    assert created.status_code == 202, created.text
    sweep = settled(api, f"/sweeps/{created.json()['id']}", SWEEP_TIMEOUT_S)
    _open(page, service, f"?view=sweeps&sweep={sweep['id']}")
    expect(page.locator("#sweep-summary")).to_contain_text("12/12 points")
    heat = _traces(page, "sweep-heat")  # q1 x r cells, each the best over q2
    assert heat["failed design"] == 2 and heat["final MSE"] == 4 and heat["best"] == 1
    coords = page.evaluate("() => document.getElementById('sweep-coords').data.map(t => t.name)")
    assert "best" in coords  # three fields: the parallel coordinates are drawn, the best point's line on top
    star = page.locator("#sweep-heat .scatterlayer .trace").last.locator("path.point")
    box = star.bounding_box()
    assert box is not None
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    expect(page).to_have_url(re.compile(rf"view=run.*run={sweep['best']['run_id']}\b"))
    expect(page.locator("#tab-run")).to_have_text(f"Run #{sweep['best']['run_id']}")


@at_both_sizes
def test_a_flat_sweep_says_it_is_flat_and_that_its_best_point_is_on_the_edge(
    page: Page, service: LiveService, api, artifacts: Path
):
    """q1 and r moved by half a per cent: every point's final MSE within a few per cent of the best. The
    summary says so, the colour bar is labelled with the spread and spans 5 % at the least (so the cells stay
    close in colour), the best point on the grid's edge is flagged, and the best values read at 4 digits."""
    body = {
        "spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 20},
        "grid": {"weights.q1": {"log": [100, 100.5], "points": 3}, "weights.r": {"log": [1, 1.005], "points": 3}},
        "name": "flat",
    }
    created = api.post("/sweeps", json=body)
    assert created.status_code == 202, created.text
    sweep = settled(api, f"/sweeps/{created.json()['id']}", SWEEP_TIMEOUT_S)
    finals = [p["final_mse"] for p in sweep["points"]]
    spread = (max(finals) - min(finals)) / min(finals)
    assert spread < 0.05, finals  # the premise: a flat landscape
    _open(page, service, f"?view=sweeps&sweep={sweep['id']}")
    expect(page.locator("#sweep-summary")).to_contain_text("9/9 points")
    verdict = page.locator("#sweep-verdict")
    expect(verdict).to_contain_text("flat: all points within")
    shown = float(re.search(r"within ([0-9.e-]+) %", verdict.inner_text()).group(1))
    assert shown == pytest.approx(spread * 100, rel=0.06), (shown, spread)
    best = sweep["best"]["params"]
    on_edge = [
        f
        for f, v in best.items()
        if v in (min(p["params"][f] for p in sweep["points"]), max(p["params"][f] for p in sweep["points"]))
    ]
    if on_edge:
        expect(verdict.locator(".edge")).to_contain_text(f"{on_edge[0]} at the")
    else:
        expect(verdict.locator(".edge")).to_have_count(0)
    marker = page.evaluate(
        "() => { const t = document.getElementById('sweep-heat').data.find(t => t.name === 'final MSE');"
        " return {cmin: t.marker.cmin, cmax: t.marker.cmax, title: t.marker.colorbar.title.text}; }"
    )
    assert "spread" in marker["title"], marker
    assert marker["cmax"] - marker["cmin"] >= math.log10(1.05) - 1e-12, marker  # 5 % at the least
    link = page.locator("#sweep-best button.link")
    assert len(re.sub(r"[^0-9]", "", link.inner_text().split(" ")[0].split("=")[1])) <= 4, link.inner_text()
    assert "weights.q1 = " in (link.get_attribute("title") or "")
    page.screenshot(
        path=str(artifacts / f"sweep-flat-{page.viewport_size['width']}x{page.viewport_size['height']}.png"),
        full_page=True,
    )


def test_a_refused_sweep_says_why_beside_each_field_in_plain_words(page: Page, service: LiveService, watch):
    """A negative log end, no points and no trials: each reason lands beside its field (the row of the swept
    field, then the trials input: the service checks the grid first), none in pydantic's words (its schema
    tags, 'Input should be'); a corrected form clears them and starts."""
    watch.allowed.add(("POST", "/api/sweeps", 422))
    _open(page, service)
    rows = page.locator("#sweep-form .sweep-fields tbody tr:not(.row-error)")
    q1 = rows.nth(0).locator("input[type=number]")
    q1.nth(0).fill("-1")
    q1.nth(2).fill("0")
    page.fill("#sweep-trials", "0")
    page.click("#sweep-start")
    q1_error = page.locator("#sweep-form .sweep-fields tr.row-error").nth(0)
    expect(q1_error).to_be_visible()
    expect(q1_error).to_contain_text("from: must be greater than 0")
    expect(q1_error).to_contain_text("points: must be greater than or equal to 1")
    expect(q1.nth(0)).to_have_attribute("aria-invalid", "true")
    form = page.locator("#sweep-form").inner_text()
    for raw in (
        "list[",
        "json-or-python",
        "tagged-union",
        "function-after",
        "constrained",
        "Input should",
        "valid list",
    ):
        assert raw not in form, (raw, form)
    q1.nth(0).fill("0.1")
    q1.nth(2).fill("2")
    page.click("#sweep-start")  # the grid is checked before the spec: the trials are refused next
    expect(page.locator("#sweep-trials-error")).to_have_text("must be greater than or equal to 1")
    expect(q1_error).to_be_hidden()
    expect(q1.nth(0)).not_to_have_attribute("aria-invalid", "true")
    page.fill("#sweep-trials", "5")
    rows.nth(1).locator("input[type=number]").nth(2).fill("2")
    page.click("#sweep-start")
    expect(page.locator("#toast")).to_contain_text("4 points")
    expect(q1_error).to_be_hidden()
    expect(page.locator("#sweep-trials-error")).to_be_empty()
