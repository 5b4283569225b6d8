"""What MLflow and W&B users look for, in Debian's Chromium against a real `ilcrc serve`, at 1024×768:
text search over runs and a remembered column chooser in the runs table; in Compare a hover that
reads every run at one trial, EMA smoothing of log MSE, a trials-to-target marker, PNG/SVG exports that carry
their legend and title, a CSV of every curve; dark mode from prefers-color-scheme. The oracles are the runs'
own metrics from the API, recomputed here."""

from __future__ import annotations

import csv
import math
import struct
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import Download, Page, expect

from tests.browser.test_dashboard import open_dashboard, row, wait_finished
from tests.support.live_server import LiveService
from tests.support.viewports import at_narrow, size_of
from tests.viewer.browser import ARTIFACTS

pytestmark = pytest.mark.browser
SCREENSHOTS = ARTIFACTS  # copied to docs/screenshots/ by hand when the dashboard changes: CI writes no tracked file
TRIALS = 40


@pytest.fixture(scope="module")
def client(service: LiveService) -> Iterator[httpx.Client]:
    with httpx.Client(base_url=f"{service.url}/api", timeout=30, headers={"X-Requested-With": "ilcrc"}) as c:
        yield c


@pytest.fixture(scope="module")
def trio(client: httpx.Client) -> list[dict]:
    """Three finished runs with names, tags and notes to search: ILC current, ILC previous, RC current."""
    made = [
        (
            "alpha ilc current",
            ["sweep-a"],
            "baseline for the lab",
            {"mode": "ilc", "models": 2, "error_path": "current"},
        ),
        ("beta ilc previous", ["sweep-a", "paper"], "", {"mode": "ilc", "models": 2, "error_path": "previous"}),
        ("gamma rc", ["sweep-b"], "slow at 17 Hz", {"mode": "rc", "models": 2, "error_path": "current"}),
    ]
    ids = []
    for name, tags, notes, scheme in made:
        body = {"spec": {"scheme": scheme, "trials": TRIALS}, "name": name, "tags": tags, "notes": notes}
        res = client.post("/runs", json=body)
        assert res.status_code == 202, res.text
        ids.append(res.json()["id"])
    runs = wait_finished(client, ids)
    assert [r["status"] for r in runs] == ["done"] * 3
    return runs


def metrics(client: httpx.Client, run_id: int) -> dict:
    return client.get(f"/runs/{run_id}/metrics").json()


def compare(page: Page, service: LiveService, ids: list[int], extra: str = "") -> None:
    open_dashboard(page, service, f"?view=compare&runs={','.join(map(str, ids))}{extra}")
    page.wait_for_function(f"() => document.getElementById('compare-effort')?.data?.length === {len(ids)}")


# ---- the runs table ----


@at_narrow
def test_search_finds_runs_by_name_tags_and_notes_and_stays_in_the_url(page: Page, service, trio):
    alpha, beta, gamma = (r["id"] for r in trio)
    open_dashboard(page, service)
    search = page.locator("#runs-search")
    for text, shown in (("baseline", {alpha}), ("sweep-a", {alpha, beta}), ("17 hz", {gamma}), ("beta paper", {beta})):
        search.fill(text)
        for run_id in (alpha, beta, gamma):
            expect(row(page, run_id)).to_have_count(1 if run_id in shown else 0)
    assert "q=beta+paper" in page.url
    page.reload()
    expect(page.locator("#runs-search")).to_have_value("beta paper")
    expect(row(page, alpha)).to_have_count(0)
    expect(row(page, beta)).to_have_count(1)
    search.fill("")
    expect(row(page, gamma)).to_have_count(1)


@at_narrow
def test_the_column_chooser_hides_columns_and_remembers_them(page: Page, service, trio):
    open_dashboard(page, service)
    header = page.locator("#runs-table thead th.col-created_at")
    cell = row(page, trio[0]["id"]).locator("td.col-created_at")
    expect(header).to_be_visible()
    page.locator("#runs-columns summary").click()
    for key in ("created_at", "min_mse"):
        page.locator(f'#runs-columns input[value="{key}"]').uncheck()
    expect(header).to_be_hidden()
    expect(cell).to_be_hidden()
    expect(page.locator("#runs-table thead th.col-min_mse")).to_be_hidden()
    page.reload()
    expect(page.locator("#health")).to_contain_text("connected")
    expect(page.locator("#runs-table thead th.col-created_at")).to_be_hidden()
    expect(page.locator("#runs-table thead th.col-final_mse")).to_be_visible()
    page.locator("#runs-columns summary").click()
    for key in ("created_at", "min_mse"):
        page.locator(f'#runs-columns input[value="{key}"]').check()
    expect(page.locator("#runs-table thead th.col-created_at")).to_be_visible()


# ---- compare ----


@at_narrow
def test_hover_reads_every_run_at_one_trial(page: Page, service, trio):
    compare(page, service, [r["id"] for r in trio])
    assert page.evaluate("document.getElementById('compare-mse').layout.hovermode") == "x unified"
    box = page.locator("#compare-mse .nsewdrag").first.bounding_box()
    page.mouse.move(box["x"] + box["width"] * 0.5, box["y"] + box["height"] * 0.5)
    label = page.locator("#compare-mse .hoverlayer")
    for run in trio:
        expect(label).to_contain_text(f"#{run['id']} {run['name']}")


def ema_of_log(values: list[float], alpha: float) -> list[float]:
    out, s = [], math.log10(values[0])
    for k, v in enumerate(values):
        s = s if k == 0 else alpha * s + (1 - alpha) * math.log10(v)
        out.append(10**s)
    return out


@at_narrow
def test_smoothing_and_the_trials_to_target_marker(page: Page, service, client, trio):
    ids = [r["id"] for r in trio]
    compare(page, service, ids)
    page.locator("#compare-smooth").select_option("0.9")
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('EMA')")
    assert "smooth=0.9" in page.url
    drawn = page.evaluate("document.getElementById('compare-mse').data.map(t => t.y)")
    for run_id, y in zip(ids, drawn, strict=True):
        expected = ema_of_log(metrics(client, run_id)["mse"], 0.9)
        assert all(math.isclose(a, b, rel_tol=1e-9) for a, b in zip(y, expected, strict=True))

    page.locator("#compare-target").select_option("0.01")
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('◆')")
    assert "target=0.01" in page.url
    for run_id in ids:
        mse = metrics(client, run_id)["mse"]
        first = next((k + 1 for k, v in enumerate(mse) if v < 0.01 * mse[0]), None)
        cell = page.locator(f'#compare-params td[data-run="{run_id}"][data-target]')
        expect(cell).to_have_text(str(first) if first else f"not in {TRIALS}")
    markers = page.evaluate(
        "document.getElementById('compare-mse').data.filter(t => t.mode === 'markers').map(t => t.x[0])"
    )
    reached = [
        k for k in (page.locator(f'#compare-params td[data-run="{i}"][data-target]').text_content() for i in ids)
    ]
    assert sorted(markers) == sorted(int(k) for k in reached if k.isdigit())
    # the view comes back from its URL
    page.reload()
    # the compare view is built once the page has its catalog: the plot may not exist yet
    page.wait_for_function("() => document.getElementById('compare-mse')?.layout?.title?.text?.includes('◆')")
    expect(page.locator("#compare-smooth")).to_have_value("0.9")
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SCREENSHOTS / f"compare-{size_of(page)}.png"))


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@at_narrow
def test_exports_carry_legend_and_title_and_the_csv_every_curve(page: Page, service, client, trio, tmp_path: Path):
    ids = [r["id"] for r in trio]
    compare(page, service, ids)
    downloads: list[Download] = []
    page.on("download", downloads.append)
    files: dict[str, list[Path]] = {}
    for fmt in ("svg", "png"):
        downloads.clear()
        page.locator(f"#export-{fmt}").click()
        while len(downloads) < 2:  # one file per plot: MSE, then effort (the listener sees every one)
            page.wait_for_event("download", timeout=30_000)
        names = sorted(d.suggested_filename for d in downloads)
        assert names == [f"compare-effort-all-axes.{fmt}", f"compare-mse-all-axes.{fmt}"]
        files[fmt] = []
        for d in sorted(downloads, key=lambda d: d.suggested_filename):
            files[fmt].append(tmp_path / d.suggested_filename)
            d.save_as(files[fmt][-1])
    effort_svg, mse_svg = (f.read_text() for f in files["svg"])
    assert "Control effort per trial (all axes)" in effort_svg
    svg = mse_svg
    assert "MSE per trial (all axes)" in svg
    for run in trio:
        assert f"#{run['id']} {run['name']}" in svg  # the legend
    assert 'class="legend"' in svg
    for png in files["png"]:
        width, height = png_size(png)
        assert width == 1100 and height > 560
    downloads.clear()

    with page.expect_download() as download:
        page.locator("#export-csv").click()
    assert download.value.suggested_filename.startswith("compare-all-axes-")
    path = tmp_path / "compare.csv"
    download.value.save_as(path)
    rows = list(csv.reader(path.open()))
    assert rows[0] == ["trial"] + [f"{what} #{r['id']} {r['name']}" for r in trio for what in ("mse", "effort")]
    assert len(rows) == TRIALS + 1 and [int(r[0]) for r in rows[1:]] == list(range(1, TRIALS + 1))
    for j, run in enumerate(trio):
        m = metrics(client, run["id"])
        assert [float(r[1 + 2 * j]) for r in rows[1:]] == m["mse"]
        assert [float(r[2 + 2 * j]) for r in rows[1:]] == m["effort"]


@at_narrow
def test_dark_mode_follows_the_system(page: Page, service, trio):
    page.emulate_media(color_scheme="dark")
    compare(page, service, [r["id"] for r in trio])
    background = page.evaluate("getComputedStyle(document.documentElement).backgroundColor")
    assert background == "rgb(20, 26, 33)"
    assert page.evaluate("document.getElementById('compare-mse').layout.paper_bgcolor") == "#1c242d"
    text = page.evaluate("getComputedStyle(document.querySelector('#compare-params td')).color")
    assert text == "rgb(219, 227, 236)"
    page.emulate_media(color_scheme="light")
    page.reload()
    page.wait_for_function("() => document.getElementById('compare-effort')?.data?.length === 3")
    assert page.evaluate("getComputedStyle(document.documentElement).backgroundColor") == "rgb(244, 246, 249)"
    assert page.evaluate("document.getElementById('compare-mse').layout.paper_bgcolor") == "#fff"
