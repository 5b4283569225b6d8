"""The Sweeps tab in Debian's Chromium against a real `ilcrc serve`: a sweep started from the form fills
its heat map live, failed designs are hatched, the best point is marked, and a click opens its run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from playwright.sync_api import Page, expect

from tests.support.live_server import LiveService
from tests.support.studies import settled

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
    rows = page.locator(".sweep-fields tbody tr")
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
