"""The Tunings tab in Debian's Chromium against a real `ilcrc serve`, at 1024×768: a small tuning started from
the form fills its best-so-far curve and its table of evaluations while it runs; "Launch with these weights" puts
the best evaluation's weights into the launch panel, and the run launched from there reproduces the evaluation's
MSE; failed and infeasible evaluations are marked, and a dot opens its run. The oracle is the tuning as
GET /api/tunings/{id} gives it."""

from __future__ import annotations

import math
import re
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.browser.test_first_use import assert_no_upload
from tests.support.live_server import LiveService
from tests.support.studies import settled
from tests.support.viewports import at_narrow, size_of

pytestmark = pytest.mark.browser

TUNING_TIMEOUT_S = 240.0
ILC = {"mode": "ilc", "models": 2, "error_path": "current"}

# Samples the curve's plotted evaluations every 50 ms from the page itself: what a user watching saw.
RECORD_JS = """() => { window.seen = [];
  setInterval(() => { const gd = document.getElementById('tuning-curve');
    if (!gd || !gd.data) return;
    const n = gd.data.filter(t => ['evaluations', 'infeasible', 'failed'].includes(t.name))
      .reduce((s, t) => s + t.x.length, 0);
    if (window.seen.at(-1) !== n) window.seen.push(n); }, 50); }"""


def _curve(page: Page) -> dict[str, dict]:
    """{trace name: {x, y}} of the best-so-far plot."""
    return page.evaluate(
        "() => Object.fromEntries(document.getElementById('tuning-curve').data.map(t => [t.name, {x: t.x, y: t.y}]))"
    )


def _kind(evaluation: dict) -> str:
    if evaluation["state"] == "fail":
        return "failed"
    return "evaluations" if evaluation["feasible"] else "infeasible"


def _assert_curve_is(page: Page, tuning: dict) -> None:
    """The curve holds every evaluation once, as its kind, at its value (the MSE of final_mse's log10), and the
    best so far after each."""
    curve = _curve(page)
    for name in ("evaluations", "infeasible", "failed"):
        numbers = sorted(e["number"] + 1 for e in tuning["evaluations"] if _kind(e) == name)
        assert sorted(curve[name]["x"]) == numbers, (name, curve[name])
    for x, y in zip(curve["evaluations"]["x"], curve["evaluations"]["y"], strict=True):
        assert y == pytest.approx(10 ** tuning["evaluations"][x - 1]["value"], rel=1e-12)
    valued = curve["evaluations"]["y"] + curve["infeasible"]["y"]
    assert all(y < min(valued) for y in curve["failed"]["y"])  # no value: below every value, never among them
    best_so_far = [None if v is None else pytest.approx(10**v, rel=1e-12) for v in tuning["best_so_far"]]
    assert curve["best so far"]["y"] == best_so_far
    assert page.evaluate("() => document.getElementById('tuning-curve').layout.yaxis.type") == "log"


@at_narrow
def test_a_tuning_from_the_form_fills_its_curve_and_table_and_launches_its_best(
    page: Page, service: LiveService, api: httpx.Client, watch, artifacts: Path
) -> None:
    size = size_of(page)
    open_dashboard(page, service, "?view=tunings")
    page.select_option("#tuning-scheme", "ilc-2-current")
    fields = page.locator("#tuning-form .sweep-fields tbody tr:not(.row-error)")
    assert [fields.nth(i).locator("select").input_value() for i in range(2)] == ["weights.q1", "weights.q2"]
    watch.allowed.add(("POST", "/api/tunings", 422))
    page.fill("#tuning-evaluations", "0")
    page.click("#tuning-start")
    # beside its field, in plain words; the form's own error line is left for what no field takes
    expect(page.locator("#tuning-evaluations-error")).to_have_text("must be greater than or equal to 1")
    expect(page.locator("#tuning-evaluations")).to_have_attribute("aria-invalid", "true")
    expect(page.locator("#tuning-error")).to_be_empty()
    page.fill("#tuning-evaluations", "6")
    page.fill("#tuning-seed", "3")
    # 1000 trials an evaluation: the six last several of the view's 1 s polls on a fast machine too (at 200 they
    # could all end between two polls, and the curve went from 0 to 6 with nothing between)
    page.fill("#tuning-trials", "1000")
    page.fill("#tuning-name", f"form tuning {size}")
    page.evaluate(RECORD_JS)
    page.click("#tuning-start")
    expect(page.locator("#toast")).to_contain_text("6 evaluations")
    expect(page).to_have_url(re.compile(r"view=tunings.*tuning=\d+"))
    tuning_id = int(re.search(r"tuning=(\d+)", page.url).group(1))
    tuning = settled(api, f"/tunings/{tuning_id}", TUNING_TIMEOUT_S)
    assert tuning["name"] == f"form tuning {size}" and tuning["fields"] == ["weights.q1", "weights.q2"]
    space = tuning["request"]["space"]  # continuous log ranges (no points): the form's defaults
    assert {k: (v["log"], v["points"]) for k, v in space.items()} == {
        "weights.q1": ([0.1, 1000], None),
        "weights.q2": ([0.01, 1], None),
    }
    assert tuning["request"]["seed"] == 3 and tuning["status"] == "done" and tuning["best"] is not None

    expect(page.locator("#tuning-summary")).to_contain_text("done · 6/6 evaluations")
    seen = page.evaluate("() => window.seen")
    assert any(0 < n < 6 for n in seen), f"the curve went {seen}: it did not fill while the tuning ran"
    _assert_curve_is(page, tuning)
    best = tuning["best"]
    rows = page.locator("#tuning-evals tbody tr")
    expect(rows).to_have_count(6)
    best_row = page.locator("#tuning-evals tbody tr.best")
    expect(best_row).to_have_attribute("data-evaluation", str(best["number"]))
    expect(best_row.locator(f'button[data-run="{best["run_ids"][0]}"]')).to_be_visible()
    # the best values at 4 significant digits (a sampled q1 has 17), 12 on hover (fmtExact)
    link = page.locator("#tuning-best button.link")
    q1 = best["params"]["weights.q1"]
    expect(link).to_contain_text(f"weights.q1={float(f'{q1:.4g}'):g}")
    assert f"weights.q1 = {q1:.12g}" in (link.get_attribute("title") or ""), (q1, link.get_attribute("title"))
    # its runs are numbered as the table numbers its evaluations, from 1
    run = api.get(f"/runs/{best['run_ids'][0]}").json()
    assert f" #{best['number'] + 1} " in run["name"], run["name"]
    assert_no_upload(page, {"tuning-curve"})
    page.screenshot(path=str(artifacts / f"tuning-form-{size}.png"))
    page.locator("#tuning-summary").evaluate("e => e.scrollIntoView({block: 'start'})")
    page.screenshot(path=str(artifacts / f"tuning-{size}.png"))

    page.click("#tuning-launch")
    expect(page.locator("#launch-form")).to_be_visible()
    expect(page.locator("#clone-note")).to_contain_text(f"Tuning #{tuning_id}")
    for name in ("q1", "q2"):
        shown = float(page.input_value(f"#f-weights-{name}"))
        assert shown == best["params"][f"weights.{name}"]
    assert page.input_value("#f-weights-r") == "1" and page.input_value("#f-trials") == "1000"  # the base spec's
    expect(page.locator("#f-mode-ilc")).to_be_checked()
    expect(page.locator("#f-error_path-current")).to_be_checked()
    page.click("#launch-btn")
    expect(page.locator("#toast")).to_contain_text("Launched run")
    (launched,) = [r for r in api.get("/runs").json()["data"] if r["name"] == f"form tuning {size} best"]
    assert launched["spec"]["weights"] == {
        "q1": best["params"]["weights.q1"],
        "q2": best["params"]["weights.q2"],
        "r": 1,
    }
    (done,) = wait_finished(api, [launched["id"]])
    assert done["status"] == "done"
    # the same spec as the evaluation's nominal run: the same numbers
    assert done["summary"]["final_mse"] == pytest.approx(best["runs"][0]["final_mse"], rel=1e-12)


def test_failed_and_infeasible_evaluations_are_marked_and_a_dot_opens_its_run(
    page: Page, service: LiveService, api: httpx.Client
) -> None:
    body = {
        "spec": {"scheme": ILC, "trials": 20},
        # 1e300: no Riccati solution, the design fails
        "space": {"weights.q1": [0.1, 10.0, 1e300], "weights.q2": {"log": [0.01, 1.0]}},
        "budget": {"trials_to_target": 19},
        "evaluations": 8,
        "seed": 1,
        "name": "with failures",
    }
    created = api.post("/tunings", json=body)
    assert created.status_code == 202, created.text
    tuning = settled(api, f"/tunings/{created.json()['id']}", TUNING_TIMEOUT_S)
    kinds = [_kind(e) for e in tuning["evaluations"]]
    assert {"evaluations", "infeasible", "failed"} <= set(kinds), kinds  # the test needs all three
    open_dashboard(page, service, f"?view=tunings&tuning={tuning['id']}")
    expect(page.locator("#tuning-summary")).to_contain_text("8/8 evaluations")
    _assert_curve_is(page, tuning)
    failed = [e for e in tuning["evaluations"] if e["state"] == "fail"]
    assert all(e["params"]["weights.q1"] == 1e300 and e["error"] for e in failed), failed
    for e in failed:  # marked, with the design's error on hover
        state = page.locator(f'#tuning-evals tr[data-evaluation="{e["number"]}"] td:has(.status)')
        expect(state.locator(".status")).to_have_text("failed")
        expect(state).to_have_attribute("title", e["error"])
    infeasible = next(e for e in tuning["evaluations"] if _kind(e) == "infeasible")
    expect(page.locator(f'#tuning-evals tr[data-evaluation="{infeasible["number"]}"] td .status')).to_have_text(
        "infeasible"
    )
    # the best is feasible and its star is the lowest feasible value
    best = tuning["best"]
    feasible = [e["value"] for e in tuning["evaluations"] if e["feasible"]]
    assert best["value"] == min(feasible) and math.isfinite(best["value"])
    star = page.locator("#tuning-curve .scatterlayer .trace").last.locator("path.point")
    box = star.bounding_box()
    assert box is not None
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    expect(page).to_have_url(re.compile(rf"view=run.*run={best['run_ids'][0]}\b"))
    expect(page.locator("#tab-run")).to_have_text(f"Run #{best['run_ids'][0]}")


def test_the_form_sends_a_weighted_objective_an_effort_budget_and_the_lab_condition(
    page: Page, service: LiveService, api: httpx.Client
) -> None:
    open_dashboard(page, service, "?view=tunings")
    page.select_option("#tuning-scheme", "rc-1-current")
    expect(page.locator("#tuning-weighted")).to_be_hidden()
    page.select_option("#tuning-objective", "weighted")
    page.fill("#tuning-w-mean_effort", "0.5")
    page.fill("#tuning-budget", "5")
    page.check("#tuning-lab")
    page.fill("#tuning-evaluations", "2")
    page.fill("#tuning-trials", "20")
    page.click("#tuning-start")
    expect(page).to_have_url(re.compile(r"tuning=\d+"))
    tuning_id = int(re.search(r"tuning=(\d+)", page.url).group(1))
    tuning = settled(api, f"/tunings/{tuning_id}", TUNING_TIMEOUT_S)
    request = tuning["request"]
    assert request["objective"] == {"final_mse": 1, "mean_effort": 0.5}  # c = 0: not sent
    assert request["budget"] == {"mean_effort": 5}
    assert request["conditions"][0] == {} and request["conditions"][1]["true_plant"]["gain"] == 1.3
    assert request["scheme"] == {"mode": "rc", "models": 1, "error_path": "current"} and request["trials"] == 20
    expect(page.locator("#tuning-summary")).to_contain_text("2/2 evaluations")
    layout = page.evaluate("() => document.getElementById('tuning-curve').layout")
    assert layout["yaxis"]["type"] == "linear"  # a weighted sum can be negative
    assert "worst case over the conditions" in layout["title"]["text"]
    for e in tuning["evaluations"]:  # an evaluation's nominal and lab runs
        links = page.locator(f'#tuning-evals tr[data-evaluation="{e["number"]}"] button[data-run]')
        expect(links).to_have_count(2)
        assert [int(b.get_attribute("data-run")) for b in links.all()] == e["run_ids"]
    curve = _curve(page)
    values = {e["number"] + 1: e["value"] for e in tuning["evaluations"] if e["value"] is not None}
    for name in ("evaluations", "infeasible"):
        for x, y in zip(curve[name]["x"], curve[name]["y"], strict=True):
            assert y == pytest.approx(values[x], rel=1e-12)
