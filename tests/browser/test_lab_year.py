"""A lab's year of runs (issue 28), in Debian's Chromium against a real `ilcrc serve` holding 613 runs: the paper
set and the classical set first (so that they are the oldest runs, far beyond the first page), then two sweeps of
300 short runs through POST /api/sweeps. Every preset shows exactly the runs its caption names; a search finds
"fig15" and says when nothing matches; the tag menu offers every tag and a filter says "N of M"; a bookmarked
comparison of old runs draws them; a tick redraws its row alone, in less than a generous bound (the real figure
is bench/runs_list.py's); 30 runs compare at lab scale. Each behaviour at 1440×900; the layout at both sizes,
with the screenshots of the runs view (docs/screenshots/runs-613-*.png)."""

from __future__ import annotations

import re
from collections.abc import Iterator

import httpx
import pytest
from playwright.sync_api import Page, expect

from tests.browser.conftest import own_service
from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.browser.test_first_use import SIZE_IDS, SIZES, fits, size_of
from tests.support.live_server import LiveService
from tests.support.studies import settled

pytestmark = [pytest.mark.browser, pytest.mark.slow]  # its 613 runs take 25-30 s to make (80 s beside two busy loops)
WIDE = {"width": 1440, "height": 900}
at_1440 = pytest.mark.parametrize("page", [WIDE], indirect=True, ids=["1440x900"])
at_both_sizes = pytest.mark.parametrize("page", SIZES, indirect=True, ids=SIZE_IDS)
SWEEP_POINTS = 300
STUDY_TIMEOUT_S = 900  # 600 short runs on the shared two cores
TICK_BOUND_MS = 250  # generous: a tick on this machine under load; the target (50 ms) is measured by the bench
KEYS = (
    "ilc-2-current",
    "ilc-2-previous",
    "rc-2-current",
    "rc-2-previous",
    "rc-1-current",
    "ilc-1-current",
    "ilc-1-previous",
)


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveService]:
    """A store of this module's own: the counts it checks are of every run in the store."""
    yield from own_service(tmp_path_factory, "lab-year")


@pytest.fixture(scope="module")
def client(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=60, headers={"X-Requested-With": "ilcrc"}) as c:
        yield c


@pytest.fixture(scope="module")
def lab(client: httpx.Client) -> dict:
    """The paper set and the classical set as the launch panel's buttons make them (names, tags, notes), with
    20 trials, then two sweeps of 300 short runs (3 trials, the X axis, 1 µm of noise; three designs each, the
    noise's seeds apart)."""
    catalog = client.get("/schemes").json()
    bodies = [
        {
            "spec": {"scheme": v["scheme"], "weights": v["weights"], "observer": v["observer"], "trials": 20},
            "name": f"fig{v['figure']} {v['key']}",
            "tags": ["paper"],
            "notes": f"§{v['section']}, Fig. {v['figure']}: {v['title']}",
        }
        for v in catalog["variants"]
    ] + [
        {"spec": {"scheme": {"family": f["family"]}, "trials": 20}, "name": f["family"], "tags": ["classical"]}
        for f in catalog["families"]
    ]
    sets = [client.post("/runs", json=body).json() for body in bodies]
    sweeps = []
    for name, q1 in (("belt sweep", [0.1, 1.0, 10.0]), ("floor sweep", [0.5, 5.0, 50.0])):
        body = {
            "spec": {
                "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
                "trials": 3,
                "axes": {"x": {}},
                "noise": {"std": 1e-6},  # the seeds draw different noise: the runs' MSEs differ in their 4th digit
            },
            "grid": {"weights.q1": q1, "noise.seed": list(range(SWEEP_POINTS // 3))},
            "name": name,
            "tags": ["sweep"],
        }
        created = client.post("/sweeps", json=body)
        assert created.status_code == 202, created.text
        sweeps.append(created.json()["id"])
    finished = wait_finished(client, [r["id"] for r in sets], timeout_s=STUDY_TIMEOUT_S)
    assert [r["status"] for r in finished] == ["done"] * len(sets)
    for sweep_id in sweeps:
        assert settled(client, f"/sweeps/{sweep_id}", STUDY_TIMEOUT_S)["status"] == "done"
    total = client.get("/runs", params={"limit": 1}).json()["count"]
    assert total == len(sets) + 2 * SWEEP_POINTS
    paper = {r["name"].split(" ")[1]: r for r in finished if "paper" in r["tags"]}
    classical = {r["name"]: r for r in finished if "classical" in r["tags"]}
    return {"paper": paper, "classical": classical, "sweeps": sweeps, "total": total}


def ticked(page: Page) -> list[int]:
    runs = re.search(r"[?&]runs=([\d,]+)", page.url)
    return sorted(int(i) for i in runs.group(1).split(",")) if runs else []


def pair_ids(paper: dict[str, dict], dim: int) -> list[int]:
    """The paper runs whose scheme has a twin that differs only in choice `dim` (0 mode, 1 models, 2 error path)."""
    parts = {k: k.split("-") for k in paper}
    twins = [
        k
        for k, p in parts.items()
        if any(q[:dim] + q[dim + 1 :] == p[:dim] + p[dim + 1 :] and q != p for q in parts.values())
    ]
    return sorted(paper[k]["id"] for k in twins)


@at_1440
def test_every_preset_shows_exactly_its_runs(page: Page, service, lab):
    paper, classical = lab["paper"], lab["classical"]
    expected = {
        "ilc-rc": pair_ids(paper, 0),
        "models": pair_ids(paper, 1),
        "error-path": pair_ids(paper, 2),
        "paper": sorted(r["id"] for r in paper.values()),
        "classical": sorted(r["id"] for r in [*paper.values(), *classical.values()]),
    }
    assert [len(v) for v in expected.values()] == [6, 6, 6, 7, 13]
    open_dashboard(page, service, "?view=compare")
    for preset, ids in expected.items():
        page.click(f'button[data-preset="{preset}"]')
        expect(page.locator(f'button[data-preset="{preset}"]')).to_have_attribute("aria-pressed", "true")
        # exactly these: none of the 600 sweep runs, which share the paper's schemes
        expect(page).to_have_url(re.compile(rf"[?&]runs={','.join(map(str, ids))}(&|$)"))
        expect(page.locator("#compare-chips .chip")).to_have_count(len(ids))
        expect(page.locator("#preset-missing")).to_be_empty()  # the sets are complete
    expect(page.locator("#preset-note")).to_contain_text("newest classical set")
    # the inverse-model baseline learns to round-off, far below the others: the log axis keeps the 10 decades under
    # the highest curve (curves.js AUTO_DECADES) and names the runs it clips
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 13", timeout=60_000)
    curves = page.evaluate("""document.getElementById('compare-mse').data.filter(t => t.mode === 'lines')
        .map(t => [t.name.split(' ')[0], Math.min(...t.y.filter(v => v > 0)), Math.max(...t.y)])""")
    floor = max(high for _, _, high in curves) * 1e-10
    clipped = sorted(name for name, low, _ in curves if low < floor)
    assert f"#{classical['inverse']['id']}" in clipped, curves
    notes = page.evaluate("(document.getElementById('compare-mse').layout.annotations || []).map(a => a.text)")
    (note,) = [n for n in notes if n.startswith("clipped below")]
    assert sorted(re.findall(r"#\d+", note)) == clipped
    low, high = page.evaluate("document.getElementById('compare-mse').layout.yaxis.range")
    assert high - low < 11
    colours = page.evaluate(
        "document.getElementById('compare-mse').data.filter(t => t.mode === 'lines').map(t => t.line.color)"
    )
    assert len(set(colours)) == 13  # a colour per run, none repeated
    page.click('button[data-preset="paper"]')
    again = page.evaluate("document.getElementById('compare-mse').data.filter(t => t.mode === 'lines')")
    # the same run keeps its colour from preset to preset
    assert all(c in colours for c in (t["line"]["color"] for t in again))


@at_1440
def test_search_finds_fig15_the_tags_are_all_offered_and_a_filter_says_n_of_m(page: Page, service, lab):
    total = lab["total"]
    open_dashboard(page, service)
    rows = page.locator("#runs-table tbody tr")
    expect(rows).to_have_count(100)  # the first page of 613
    expect(page.locator("#runs-summary")).to_have_text(f"100 of {total} runs · 0 ticked")
    page.locator("#runs-search").fill("fig15")
    expect(rows).to_have_count(1)
    expect(rows.first).to_have_attribute("data-id", str(lab["paper"]["ilc-2-current"]["id"]))
    expect(page.locator("#runs-summary")).to_have_text(f"1 of 1 matching “fig15” ({total} runs in all) · 0 ticked")
    assert "q=fig15" in page.url
    page.locator("#runs-search").fill("nothing like this")
    expect(page.locator("#runs-empty")).to_contain_text(f"No run matches “nothing like this” among the {total} runs.")
    expect(rows).to_have_count(0)
    page.locator("#runs-empty").get_by_role("button", name="Show every run").click()
    expect(rows).to_have_count(100)

    tags = page.locator("#filter-tag option").evaluate_all("options => options.map(o => o.value)")
    assert set(tags) == {"", "paper", "classical", "sweep", *(f"sweep-{i}" for i in lab["sweeps"])}
    sweep = f"sweep-{lab['sweeps'][1]}"
    page.select_option("#filter-tag", sweep)
    expect(page.locator("#runs-summary")).to_have_text(
        f"100 of {SWEEP_POINTS} matching tag {sweep} ({total} runs in all) · 0 ticked"
    )
    page.locator("#runs-more").click()
    expect(rows).to_have_count(200)
    page.locator("#runs-more").click()
    expect(rows).to_have_count(SWEEP_POINTS)
    expect(page.locator("#runs-more")).to_be_hidden()
    shown = {int(i) for i in rows.evaluate_all("rs => rs.map(r => r.dataset.id)")}
    assert len(shown) == SWEEP_POINTS
    page.reload()  # the query is in the URL
    expect(page.locator("#filter-tag")).to_have_value(sweep)
    page.locator("#runs-clear").click()
    expect(page.locator("#runs-summary")).to_have_text(f"100 of {total} runs · 0 ticked")


@at_1440
def test_a_bookmarked_comparison_of_old_runs_draws_them(page: Page, service, lab):
    ids = sorted(r["id"] for r in lab["paper"].values())
    assert max(ids) < lab["total"] - 100  # older than anything on the runs table's first page
    open_dashboard(page, service, f"?view=compare&runs={','.join(map(str, ids))}")
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 7", timeout=60_000)
    expect(page.locator("#sel-count")).to_have_text("7")
    expect(page.locator("#compare-chips .chip")).to_have_count(7)
    names = page.evaluate("document.getElementById('compare-mse').data.map(t => t.name)")
    assert sorted(names) == sorted(f"#{r['id']} {r['name']}" for r in lab["paper"].values())
    expect(page.locator("#compare-params thead th.run")).to_have_count(7)


@at_1440
def test_a_tick_redraws_its_row_alone_and_ranges_and_every_shown_run_can_be_ticked(page: Page, service, lab):
    open_dashboard(page, service)
    rows = page.locator("#runs-table tbody tr")
    for n in (200, 300):
        page.locator("#runs-more").click()
        expect(rows).to_have_count(n)
    # a tick: the time from the click to the next frame, and the rows it replaced (none: it changes one row's state)
    measured = page.evaluate("""async () => {
        const body = document.querySelector('#runs-table tbody');
        let replaced = 0;
        new MutationObserver((changes) => { replaced += changes.reduce((n, c) => n + c.addedNodes.length, 0); })
            .observe(body, { childList: true });
        const times = [];
        const boxes = [...body.querySelectorAll('td.sel input')];
        for (const box of boxes.slice(0, 20)) {
            times.push(await new Promise((done) => {
                const t0 = performance.now(); box.click();
                requestAnimationFrame(() => setTimeout(() => done(performance.now() - t0)));
            }));
        }
        times.sort((a, b) => a - b);
        return { median: times[10], replaced, selected: body.querySelectorAll('tr.selected').length };
    }""")
    assert measured["replaced"] == 0 and measured["selected"] == 20, measured
    assert measured["median"] < TICK_BOUND_MS, f"a tick took {measured['median']:.0f} ms (median of 20)"
    expect(page.locator("#sel-count")).to_have_text("20")
    page.get_by_role("button", name="Untick all").click()
    expect(page.locator("#runs-table tbody tr.selected")).to_have_count(0)

    boxes = page.locator("#runs-table tbody td.sel input")
    boxes.nth(3).click()
    boxes.nth(12).click(modifiers=["Shift"])  # rows 3 to 12
    expect(page.locator("#runs-table tbody tr.selected")).to_have_count(10)
    first_ids = rows.evaluate_all("rs => rs.slice(3, 13).map(r => Number(r.dataset.id))")
    assert ticked(page) == sorted(first_ids)
    page.locator("#tick-shown").click()
    expect(page.locator("#runs-table tbody tr.selected")).to_have_count(300)
    expect(page.locator("#sel-count")).to_have_text("300")
    page.locator("#tick-shown").click()
    expect(page.locator("#runs-table tbody tr.selected")).to_have_count(0)


@at_both_sizes
def test_600_runs_fit_the_runs_view_and_30_compare_at_lab_scale(page: Page, service, lab, artifacts):
    size = size_of(page)
    open_dashboard(page, service)
    expect(page.locator("#runs-table tbody tr")).to_have_count(100)
    page.screenshot(path=str(artifacts / f"runs-{lab['total']}-{size}.png"))
    over = page.locator("#view-runs .table-wrap").evaluate("e => e.scrollWidth - e.clientWidth")
    assert over <= 1, f"the runs table scrolls sideways by {over} px"
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")

    thirty = page.locator("#runs-table tbody tr").evaluate_all("rs => rs.slice(0, 30).map(r => Number(r.dataset.id))")
    open_dashboard(page, service, f"?view=compare&runs={','.join(map(str, thirty))}")
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 30", timeout=60_000)
    legend = page.locator("#compare-legend").bounding_box()
    assert legend["height"] < page.viewport_size["height"] / 6, f"the legend takes {legend['height']:.0f} px"
    page.locator("#compare-params").scroll_into_view_if_needed()
    assert fits(page, "#compare-params"), "What differs scrolls sideways"
    assert page.evaluate("document.documentElement.scrollWidth <= window.innerWidth")
    expect(page.locator("#compare-params")).to_have_attribute("data-layout", "by-run")  # a row per run
    colours = page.evaluate("document.getElementById('compare-mse').data.map(t => t.line.color)")
    assert len(set(colours)) == 30
    page.locator("#compare-legend summary").click()  # collapsed: the plots come up
    expect(page.locator("#compare-chips")).to_be_hidden()
    page.screenshot(path=str(artifacts / f"compare-30-{size}.png"))
    page.locator("#compare-legend summary").click()
    expect(page.locator("#compare-chips")).to_be_visible()
