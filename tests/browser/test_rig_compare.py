"""The compare view grouped by condition (issue 18), in Debian's Chromium against a real `ilcrc serve`
of its own, at 1024×768: the seven variants under two conditions, coloured by variant with a line style and an
MSE panel per condition, a table variant × condition whose lowest final MSE per condition is the runs' own,
ILC vs RC pair by pair per condition, all seven per condition, and the grouping kept in the URL across a
reload."""

from __future__ import annotations

import re
from collections.abc import Iterator

import httpx
import pytest
from playwright.sync_api import Page, expect
from playwright.sync_api import TimeoutError as PlaywrightTimeout

from ilcrc.engine.defaults import VARIANTS
from tests.browser.conftest import own_service
from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.support.live_server import LiveService
from tests.support.viewports import at_narrow, size_of

pytestmark = pytest.mark.browser
LAB = "friction + saturation (limit 8), gain 1.3"
CONDITIONS = {
    "design model": {},
    LAB: {"rig": {"friction": {}, "saturation": {"limit": 8.0}, "seed": 2}, "true_plant": {"gain": 1.3}},
}


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    """A store of this module's runs only: the presets pick one run per variant and condition among every run."""
    yield from own_service(tmp_path_factory, "rig-compare")


@pytest.fixture(scope="module")
def client(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers={"X-Requested-With": "ilcrc"}) as c:
        yield c


@pytest.fixture(scope="module")
def runs(client: httpx.Client) -> dict[tuple[str, str], dict]:
    """The seven variants under each condition, 20 trials, tagged "paper" as the presets ask: (variant key, condition
    label) -> the finished run."""
    made = {}
    for label, extra in CONDITIONS.items():
        for v in VARIANTS:
            spec = {"scheme": v.scheme.model_dump(), "trials": 20, **extra}
            body = {"spec": spec, "name": f"{v.scheme.key} / {label}", "tags": ["paper"]}  # the presets' set
            res = client.post("/runs", json=body)
            assert res.status_code == 202, res.text
            made[v.scheme.key, label] = res.json()["id"]
    finished = wait_finished(client, list(made.values()))
    assert [r["status"] for r in finished] == ["done"] * len(made)
    by_id = {r["id"]: r for r in finished}
    return {key: by_id[run_id] for key, run_id in made.items()}


def panels(page: Page) -> dict[str, list[tuple[str, str, int]]]:
    """Per condition panel: (run name, colour, points) of each curve."""
    return page.evaluate("""() => Object.fromEntries([...document.querySelectorAll('#compare-groups .plot.panel')]
        .map(p => [p.dataset.condition, p.data.map(t => [t.name, t.line.color, t.y.length])]))""")


@at_narrow
def test_compare_groups_the_seven_variants_by_condition(page: Page, service, runs, artifacts):
    ids = ",".join(str(r["id"]) for r in runs.values())
    open_dashboard(page, service, f"?view=compare&runs={ids}")
    expect(page.locator("#compare-chips .chip")).to_have_count(14)
    expect(page.locator("#compare-groups .plot.panel")).to_have_count(0)
    page.check("#compare-group")
    expect(page).to_have_url(re.compile(r"group=condition"))
    # drawn once every curve has its 20 trials: until a run's metrics arrive its curve is what its events gave
    try:
        page.wait_for_function(
            "() => [...document.querySelectorAll('#compare-groups .plot.panel')]"
            ".filter(p => p.data?.length === 7 && p.data.every(t => t.y.length === 20)).length === 2"
        )
    except PlaywrightTimeout:
        raise AssertionError(f"two panels of 7 curves of 20 trials never showed: {panels(page)}") from None
    shown = panels(page)
    assert set(shown) == set(CONDITIONS)
    for label, curves in shown.items():
        assert sorted(name for name, _, _ in curves) == sorted(
            f"#{runs[v.scheme.key, label]['id']} {v.scheme.key} / {label}" for v in VARIANTS
        )
        assert all(points == 20 for _, _, points in curves)
    colour = {label: {name.split(" ")[1]: c for name, c, _ in curves} for label, curves in shown.items()}
    assert colour["design model"] == colour[LAB] and len(set(colour[LAB].values())) == 7  # one colour per variant
    dashes = page.evaluate(
        "() => Object.fromEntries(document.getElementById('compare-mse').data.map(t => [t.name, t.line.dash]))"
    )
    for (_, label), run in runs.items():
        assert dashes[f"#{run['id']} {run['name']}"] == ("solid" if label == "design model" else "dash")

    # the table variant x condition: each cell is its run, the lowest final MSE of each condition marked
    table = page.locator("#compare-by-condition")
    expect(table.locator("tbody tr")).to_have_count(7)
    for label in CONDITIONS:
        cells = table.locator(f'td[data-condition="{label}"]')
        expect(cells).to_have_count(7)
        best = min((r for (_, c), r in runs.items() if c == label), key=lambda r: r["summary"]["final_mse"])
        expect(table.locator(f'td.best[data-condition="{label}"]')).to_have_attribute("data-run", str(best["id"]))

    # ILC vs RC, pair by pair under each condition (three pairs each: ILC-1-previous has no RC twin)
    page.click('button[data-preset="ilc-rc"]')
    expect(page).to_have_url(re.compile(r"preset=ilc-rc.*group=condition|group=condition.*preset=ilc-rc"))
    for label in CONDITIONS:
        expect(page.locator(f'#compare-pairs table[data-condition="{label}"] tbody tr')).to_have_count(3)
    expect(page.locator("#compare-chips .chip")).to_have_count(12)
    expect(page.locator("#preset-note")).to_contain_text("Grouped by condition (2)")
    page.locator("#compare-groups").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / f"dashboard-compare-by-condition-{size_of(page)}.png"))

    page.reload()
    expect(page.locator("#compare-group")).to_be_checked()
    expect(page.locator("#compare-pairs table[data-condition]")).to_have_count(2)
    # "All seven" grouped: one run per variant and condition, no pair tables
    page.click('button[data-preset="paper"]')
    expect(page.locator("#compare-chips .chip")).to_have_count(14)
    expect(page.locator("#compare-pairs table")).to_have_count(0)
    expect(page.locator("#preset-note")).to_contain_text("one MSE panel per condition")
    page.uncheck("#compare-group")
    expect(page.locator("#compare-groups .plot.panel")).to_have_count(0)
    assert "group=" not in page.url
