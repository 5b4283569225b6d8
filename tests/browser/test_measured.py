"""Measured runs in the dashboard (Debian's Chromium, a real `ilcrc serve` of the module's own): marked in the runs
table and followed live while a bridge streams them; the compare preset "Measured vs simulated" (the newest measured
runs and their design runs, asked of the server) draws them dotted beside the simulated run of the same spec
("measured" / "simulated" on every curve, chip and in the table; screenshots at 1440×900 and 1024×768 in
test-artifacts/, copied to docs/screenshots/ by hand); the run detail shows a measured trial and its difference from
the simulation; the 3D view plays a measured trial."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import httpx
import numpy as np
import pytest
from playwright.sync_api import Page, expect

from ilcrc.engine import run as run_spec
from tests.browser.conftest import own_service
from tests.browser.test_dashboard import open_dashboard, row, wait_finished
from tests.browser.test_first_use import SIZE_IDS, SIZES, size_of
from tests.support.live_server import LiveService
from tests.support.view3d import the_view, wait_view

pytestmark = pytest.mark.browser
at_both_sizes = pytest.mark.parametrize("page", SIZES, indirect=True, ids=SIZE_IDS)

SPEC = {
    "scheme": {"mode": "ilc", "models": 2, "error_path": "current"},
    "trials": 12,
    "axes": {"x": {}, "y": {}},
    "rig": {"friction": {}},
}
RIG = {"true_plant": {"gain": 1.15, "pole_scale": 0.0}, "noise": {"std": 2e-5, "seed": 9}}
"""The rig the trials were measured on: 15 % more gain than the model, and an encoder's noise."""


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory):
    """Its own store: the preset shows the newest measured runs of the whole store, which are then this module's."""
    yield from own_service(tmp_path_factory, "measured")


@pytest.fixture(scope="module")
def rig_trials() -> dict[str, dict[str, np.ndarray]]:
    """What the rig measured: y = r - e (noise included) and u per axis, (trials, N, 1)."""
    result = run_spec({**SPEC, **RIG})
    return {name: {"y": axis.r - axis.e, "u": axis.u} for name, axis in result.axes.items()}


@pytest.fixture(scope="module")
def runs(service: LiveService, rig_trials: dict) -> dict[str, int]:
    """The design run (simulated) and a measured run of it (an uploaded NPZ file)."""
    with httpx.Client(base_url=f"{service.url}/api", headers={"X-Requested-With": "ilcrc"}, timeout=60) as api:
        created = api.post("/runs", json={"spec": SPEC, "name": "gantry, model"})
        assert created.status_code == 202, created.text
        (design,) = wait_finished(api, [created.json()["id"]])
        out = io.BytesIO()
        fields = {f"{s}_{axis}": x[s][..., 0] for axis, x in rig_trials.items() for s in ("y", "u")}
        np.savez(out, dt=0.01, units=np.array(["t=s", "y=m", "u=V"]), **fields)
        uploaded = api.post(
            f"/runs/{design['id']}/measurements",
            content=out.getvalue(),
            params={"name": "gantry, rig"},
            headers={"Content-Type": "application/octet-stream"},
        )
        assert uploaded.status_code == 201, uploaded.text
    return {"design": design["id"], "measured": uploaded.json()["id"]}


def _b64(x: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(x, dtype="<f8").tobytes()).decode()


def test_a_streamed_measured_run_is_marked_and_followed_live(page: Page, service, api, runs, rig_trials) -> None:
    opened = api.post(
        f"/runs/{runs['design']}/measured",
        json={"trials": 4, "name": "streaming rig", "source": {"tool": "ilcrc rig bridge"}},
    )
    assert opened.status_code == 201, opened.text
    run_id = opened.json()["id"]
    # its trials are sent once the dashboard follows the run's event stream: each is then one event on it
    with page.expect_response(lambda answer: answer.url.endswith(f"/api/runs/{run_id}/events")):
        open_dashboard(page, service)
    mine = row(page, run_id)
    expect(mine.locator(".tag.measured")).to_have_text(f"measured · #{runs['design']}")
    expect(row(page, runs["design"]).locator(".tag.measured")).to_have_count(0)
    progress = mine.locator(".progress")
    for k in range(1, 5):
        body = {"axes": {a: {"y": _b64(x["y"][k - 1]), "u": _b64(x["u"][k - 1])} for a, x in rig_trials.items()}}
        assert api.put(f"/runs/{run_id}/measured/trials/{k}", json=body).status_code == 200
        expect(progress).to_have_attribute("data-trial", str(k))  # from the run's event stream, as it goes
        expect(progress).to_have_attribute("data-status", "running")
    api.post(f"/runs/{run_id}/measured/finish", json={"ended": "the rig ended the run after 4 trial(s)"})
    expect(progress).to_have_attribute("data-status", "done")
    assert progress.get_attribute("data-events") == "4"


@at_both_sizes
def test_measured_vs_simulated_draws_the_rig_beside_the_model(page: Page, service, runs, artifacts: Path) -> None:
    open_dashboard(page, service)
    page.get_by_role("tab", name="Compare").click()
    page.locator("button[data-preset='measured']").click()
    expect(page.locator("#preset-note")).to_contain_text("beside the simulated runs of their designs (solid)")
    page.wait_for_function("() => document.getElementById('compare-mse')?.data?.length >= 2")
    traces = page.evaluate("""() => document.getElementById('compare-mse').data
        .map(t => ({name: t.name, dash: t.line.dash, color: t.line.color, n: t.y.length}))""")
    by_id = {int(t["name"].split()[0][1:]): t for t in traces}
    measured, design = by_id[runs["measured"]], by_id[runs["design"]]
    assert measured["name"].endswith("(measured)") and measured["dash"] == "dot" and measured["n"] == 12
    assert design["name"].endswith("(simulated)") and design["dash"] == "solid"
    assert measured["color"] == design["color"]  # one colour per design, the kind in the line
    kinds = [t for t in traces if t["name"].endswith("(measured)")]
    assert len({t["dash"] for t in kinds}) == len(kinds) and "solid" not in {t["dash"] for t in kinds}
    kind_row = page.locator(f"td.diff[data-key='kind'][data-run='{runs['measured']}']")
    expect(kind_row).to_have_text("a rig (measured)")
    expect(page.locator(f"td.diff[data-key='kind'][data-run='{runs['design']}']")).to_have_text("the model (simulated)")
    chips = page.locator("#compare-chips .chip")
    expect(chips.filter(has_text=f"#{runs['measured']}")).to_contain_text("measured")
    expect(chips.filter(has_text=f"#{runs['design']}")).to_contain_text("simulated")
    page.screenshot(path=str(artifacts / f"compare-measured-vs-simulated-{size_of(page)}.png"), full_page=False)


def test_the_run_detail_shows_a_measured_trial_minus_the_simulation(
    page: Page, service, runs, rig_trials, artifacts: Path
) -> None:
    open_dashboard(page, service, f"?view=run&run={runs['measured']}&trial=3")
    expect(page.locator(".detail-head .tag.measured")).to_have_text(f"measured · #{runs['design']}")
    caption = page.locator("#measured-caption")
    expect(caption).to_contain_text("Largest |measured − simulated| in trial 3")
    simulated = httpx.get(f"{service.url}/api/runs/{runs['design']}/trials/3", timeout=30).json()["axes"]
    worst = max(float(np.max(np.abs(rig_trials[a]["y"][2, :, 0] - np.array(simulated[a]["y"][0])))) for a in ("x", "y"))
    assert float(caption.get_attribute("data-worst-y")) == pytest.approx(worst, rel=1e-12)
    names = page.evaluate("document.getElementById('detail-measured').data.map(t => t.name)")
    assert names == ["X Δy", "X Δe", "Y Δy", "Y Δe"]
    expect(page.locator("#rig-caption")).to_contain_text("Measured on a rig")
    page.locator("button[aria-label='next trial']").click()
    expect(caption).to_contain_text("in trial 4")
    page.locator("#detail-measured").screenshot(path=str(artifacts / "run-detail-measured-difference.png"))


def test_the_3d_view_plays_a_measured_trial(page: Page, service, runs) -> None:
    open_dashboard(page, service, f"?view=run&run={runs['measured']}&trial=5&3d=1")
    frame = the_view(page)
    assert wait_view(service, page, trial=5)["run"] == runs["measured"]
    shown = {kind: _view_mse(service, runs[kind], 5) for kind in ("measured", "design")}
    assert shown["measured"] != shown["design"]  # the rig's trial, not its design's simulation
    expect(frame.get_by_text(f"Trial 5 of 12 · MSE {shown['measured']} m²")).to_be_attached()  # in the folded panel


def _view_mse(service: LiveService, run_id: int, k: int) -> str:
    """Trial k's MSE as the 3D view writes it: over the trial and the three axes (an absent axis is zero)."""
    axes = httpx.get(f"{service.url}/api/runs/{run_id}/trials/{k}", timeout=30).json()["axes"]
    e = np.array([axis["e"][0] for axis in axes.values()])
    return f"{float(np.sum(e**2)) / (3 * e.shape[1]):.3g}"
