"""The classical baselines in the dashboard (Debian's Chromium, a real `ilcrc serve`): the family selector (inside
its field at 1280 px) and its parameters in the launch panel, a 422 beside a learning parameter, and the "Paper vs
classical" preset, whose "What differs" shows the settings that do not apply to a family as such."""

from __future__ import annotations

import re
from pathlib import Path

import httpx
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import launched_since, newest_id, open_dashboard, row, wait_finished
from tests.support.live_server import LiveService


def test_a_baseline_is_launched_from_its_family_and_its_parameter_errors_land_beside_them(
    page: Page, service: LiveService, api: httpx.Client, watch
) -> None:
    watch.allowed.add(("POST", "/api/runs", 422))
    before = newest_id(api)
    open_dashboard(page, service)
    assert page.viewport_size == {"width": 1280, "height": 800}
    inside = """() => { const s = document.getElementById('f-family').getBoundingClientRect();
        const f = document.querySelector('#launch-form fieldset.family').getBoundingClientRect();
        const panel = document.getElementById('launch-form').getBoundingClientRect();
        return [s.right <= f.right, f.right <= panel.right]; }"""
    for family in ("internal-model", "phase-lead", "plug-in-rc"):  # the select's width is its longest option's
        page.select_option("#f-family", family)
        assert page.evaluate(inside) == [True, True], f"the family select overflows its field ({family})"
    page.select_option("#f-family", "phase-lead")
    expect(page.locator("#fs-weights")).to_be_hidden()
    expect(page.locator("#launch-form fieldset.rig")).to_be_hidden()  # a baseline's simulation applies no rig
    expect(page.locator("#family-note")).to_contain_text("stabilising feedback controller")
    expect(page.locator("#f-learning-lead")).to_have_value("3")
    page.fill("#f-learning-gamma", "-1")
    page.click("#launch-btn")
    expect(page.locator("#err-learning-gamma")).to_contain_text("greater than 0")
    page.fill("#f-learning-gamma", "30")
    page.fill("#f-learning-lead", "2")
    page.click("#launch-btn")
    expect(page.locator("#toast")).to_contain_text("Launched run")
    (run,) = [r for r in launched_since(api, before) if r["scheme"].get("family") == "phase-lead"]
    assert run["spec"]["scheme"] == {"family": "phase-lead"} and not {"weights", "rig"} & set(run["spec"])
    assert run["spec"]["learning"] == {"gamma": 30, "q_cutoff_hz": 10, "lead": 2}
    (done,) = wait_finished(api, [run["id"]])
    assert done["status"] == "done"
    expect(row(page, run["id"])).to_contain_text("phase-lead")


def test_paper_vs_classical_compares_the_seven_variants_with_the_six_baselines(
    page: Page, service: LiveService, api: httpx.Client, artifacts: Path
) -> None:
    before = newest_id(api)
    open_dashboard(page, service)
    page.click("#paper-btn")
    expect(page).to_have_url(re.compile(r"preset=ilc-rc"), timeout=60_000)
    page.click("#classical-btn")
    expect(page).to_have_url(re.compile(r"preset=classical"), timeout=60_000)
    ids = [r["id"] for tag in ("paper", "classical") for r in launched_since(api, before, tag=tag)]
    assert len(ids) == 13
    assert [r["status"] for r in wait_finished(api, ids)] == ["done"] * 13
    page.click('button[data-preset="classical"]')
    page.wait_for_function(
        """() => { const p = document.getElementById('compare-mse');
        return p.data && p.data.length === 13 && p.data.every(t => t.y.length === 200); }""",
        timeout=60_000,
    )
    names = page.evaluate("() => document.getElementById('compare-mse').data.map(t => t.name)")
    assert sum("classical" in n or any(f in n for f in ("p-type", "gradient", "plug-in-rc")) for n in names) >= 3
    # What differs: a family's mode is its own, its internal models and LQR weights do not apply (an em dash that
    # says why on hover); nothing is claimed to be a "default"
    runs = {r["id"]: r for r in launched_since(api, before) if r["id"] in ids}
    cell = lambda key, run_id: page.locator(f'#compare-params td[data-key="{key}"][data-run="{run_id}"]')  # noqa: E731
    for run_id, run in runs.items():
        family = run["scheme"].get("family")
        expect(cell("scheme.family", run_id)).to_have_text(family or "internal-model")
        expect(cell("scheme.mode", run_id)).to_have_text(run["scheme"]["mode"])
        for key in ["scheme.models", "scheme.error_path", "weights.q1"] if family else []:
            expect(cell(key, run_id)).to_have_text("—")
            expect(cell(key, run_id)).to_have_attribute("title", re.compile("^does not apply"))
    for key in ("scheme.mode", "scheme.models", "scheme.error_path", "weights.q1", "weights.q2"):
        expect(page.locator(f'#compare-params td[data-key="{key}"]', has_text="default")).to_have_count(0)
    page.screenshot(path=str(artifacts / "dashboard-paper-vs-classical.png"))
