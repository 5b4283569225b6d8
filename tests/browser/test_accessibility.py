"""Issue 28: axe-core (the accessibility engine browsers' own audit tools use) finds no serious or critical
violation in any view of the dashboard, at 1440×900 and 1024×768, in the light and the dark colour scheme."""

from __future__ import annotations

from collections.abc import Callable

import httpx
import pytest
from axe_playwright_python.base import AXE_SCRIPT
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import open_dashboard, row, wait_finished
from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService
from tests.support.studies import settled
from tests.support.viewports import SIZE_IDS, SIZES

pytestmark = pytest.mark.browser

SERIOUS = {"serious", "critical"}
SCHEMES = ("light", "dark")


@pytest.fixture(scope="module")
def lab(service: LiveService) -> dict[str, list[int] | int]:
    """What each view draws: a done ILC and RC run, a failed run, and a sweep of four points."""
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers=CLIENT_HEADERS) as api:
        return _make_lab(api)


def _make_lab(api: httpx.Client) -> dict[str, list[int] | int]:
    specs = [
        ({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 5}, "ilc for axe"),
        ({"scheme": {"mode": "rc", "models": 1, "error_path": "current"}, "trials": 5}, "rc for axe"),
        # B = 0: not stabilisable, so the run fails with its reason, which the table and the detail show
        ({"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 2,
          "axes": {"x": {"plant": {"dt": 0.01, "a": [[0.5]], "b": [[0.0]], "c": [[1.0]], "d": [[0.0]]}}}},
         "fails for axe"),
    ]  # fmt: skip
    ids = []
    for spec, name in specs:
        created = api.post("/runs", json={"spec": spec, "name": name})
        assert created.status_code == 202, created.text
        ids.append(created.json()["id"])
    statuses = [run["status"] for run in wait_finished(api, ids)]
    assert statuses == ["done", "done", "failed"], statuses
    sweep = api.post(
        "/sweeps",
        json={
            "spec": {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 5},
            "grid": {"weights.q1": {"log": [1, 100], "points": 2}, "weights.r": {"log": [1, 10], "points": 2}},
            "name": "sweep for axe",
        },
    )
    assert sweep.status_code == 202, sweep.text
    assert settled(api, f"/sweeps/{sweep.json()['id']}", 180)["status"] == "done"
    return {"runs": ids, "sweep": sweep.json()["id"]}


def serious_violations(page: Page) -> list[str]:
    """axe-core's serious and critical findings on the page as it is: rule, impact, and the first nodes (axe is
    loaded into the page once, by the first call after a navigation)."""
    if not page.evaluate("() => typeof axe !== 'undefined'"):
        page.evaluate(AXE_SCRIPT)
    found = page.evaluate("() => axe.run({resultTypes: ['violations']})")["violations"]
    return [
        f"{v['id']} ({v['impact']}, {len(v['nodes'])} nodes): {v['help']}; e.g. "
        + " | ".join(str(n["target"][0]) for n in v["nodes"][:3])
        for v in found
        if v["impact"] in SERIOUS
    ]


def _views(page: Page, service: LiveService, lab: dict) -> dict[str, Callable[[], object]]:
    ilc, rc, failing = lab["runs"]
    return {
        "runs": lambda: (open_dashboard(page, service), expect(row(page, failing)).to_be_visible()),
        "compare": lambda: (
            open_dashboard(page, service, f"?view=compare&runs={ilc},{rc}"),
            page.wait_for_function("() => (document.getElementById('compare-mse')?.data || []).length >= 2"),
        ),
        "run detail": lambda: (
            open_dashboard(page, service, f"?view=run&run={ilc}"),
            expect(page.locator("#tab-run")).to_have_text(f"Run #{ilc}"),
            expect(page.locator("#detail-analysis .fact").first).to_be_visible(),
        ),
        "failed run": lambda: (
            open_dashboard(page, service, f"?view=run&run={failing}"),
            expect(page.locator("#tab-run")).to_have_text(f"Run #{failing}"),
        ),
        "sweep": lambda: (
            open_dashboard(page, service, f"?view=sweeps&sweep={lab['sweep']}"),
            expect(page.locator("#sweep-summary")).to_contain_text("4/4 points"),
        ),
        "tunings": lambda: (
            open_dashboard(page, service, "?view=tunings"),
            expect(page.locator("#tuning-form")).to_be_visible(),
        ),
    }


VIEWS = ["runs", "compare", "run detail", "failed run", "sweep", "tunings"]


@pytest.mark.parametrize("view", VIEWS)
def test_no_serious_violation_at_either_size_light_or_dark(page: Page, service: LiveService, watch, lab, view):
    watch.allowed.add(("GET", f"/api/runs/{lab['runs'][2]}/analysis", 422))  # its design fails: the detail says why
    _views(page, service, lab)[view]()  # the view once; its layout and colours then change in place
    found: list[str] = []
    for size, size_id in zip(SIZES, SIZE_IDS, strict=True):
        page.set_viewport_size(size)
        for scheme in SCHEMES:
            page.emulate_media(color_scheme=scheme)
            found += [f"{size_id}, {scheme}: {v}" for v in serious_violations(page)]
    assert not found, "\n".join(found)
