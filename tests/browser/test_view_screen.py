"""What the embedded 3D view puts on the screen, in Debian's Chromium against a real `ilcrc serve`: viser's
control panel clear of the gantry and world labels that do not overlap, at 1440×900 and 1024×768 and full screen
(the layout is what is checked), and the marks of where a rig run's friction and saturation bite, at 1024×768
(the smaller canvas: the smaller dots, and fewer pixels to render). The views are opened still (`play=0`): what
is checked does not move. A test fails on any console error, the view's included.

viser draws its labels in WebGL (v1.1.1: instanced glyph quads, no DOM), so their rectangles are computed: the
camera as the browser reports it (GET /api/viewer/tabs/{tab}), the canvas size from the iframe, the anchors the
view chose (placement.place_labels, run again on that camera) and the text as Chromium measures it in the
view's own font stack. The panel is measured in the view's DOM."""

from __future__ import annotations

import re
import time
import urllib.parse
from collections.abc import Callable, Iterator

import httpx
import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import ConsoleMessage, FrameLocator, Page, expect

from ilcrc.viewer import layout
from ilcrc.viewer.marks import Bites, Rigs
from ilcrc.viewer.placement import ERROR_ANCHOR, ERROR_OFFSET, ERROR_TEXT, frame, place_labels
from ilcrc.viewer.projection import LABEL_EM_PX, Camera, Rect, label_rect, text_size
from ilcrc.viewer.signals import TrialSignals
from tests.browser.test_dashboard import open_dashboard, wait_finished
from tests.support.api import CLIENT_HEADERS
from tests.support.live_server import LiveService
from tests.support.studies import until
from tests.support.view3d import FOLDER, VIEW_WAIT_S, the_view, view_state, wait_view
from tests.support.viewports import at_both_sizes, at_narrow, size_of
from tests.viewer.browser import ARTIFACTS, PANEL_LABEL
from tests.viewer.test_marks import RIG_SPEC

pytestmark = pytest.mark.browser
FONT_STACK = '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif'
"""viser's LABEL_FONT_STACK (client/src/label/GlyphAtlas.ts)."""


@pytest.fixture(scope="module")
def runs(service: LiveService) -> dict[str, dict]:
    """A rig run (friction on every axis, saturation on X and Y) and a plain one, both done."""
    plain = {"scheme": {"mode": "ilc", "models": 2, "error_path": "current"}, "trials": 3}
    with httpx.Client(base_url=f"{service.url}/api", headers=CLIENT_HEADERS, timeout=30) as api:
        ids = {}
        for name, spec in (("rig", RIG_SPEC), ("plain", plain)):
            created = api.post("/runs", json={"spec": spec, "name": name})
            assert created.status_code == 202, created.text
            ids[name] = created.json()["id"]
        done = wait_finished(api, list(ids.values()))
    assert all(run["status"] == "done" for run in done), done
    return dict(zip(ids, done, strict=True))


@pytest.fixture
def console_errors(page: Page) -> Iterator[list[str]]:
    """Console errors of every frame, the view's (another origin, which the page fixture leaves out) included."""
    errors: list[str] = []

    def collect(msg: ConsoleMessage) -> None:
        if msg.type == "error":
            errors.append(f"{msg.text} ({(msg.location or {}).get('url', '')})")

    page.on("console", collect)
    yield errors
    assert not errors, "\n".join(errors)


def browser_camera(state: dict, width: float, height: float) -> Camera:
    camera = state["camera"]
    return Camera(
        tuple(camera["position"]), tuple(camera["look_at"]), camera["fov"], width, height, up=tuple(camera["up"])
    )


def canvas_size(page: Page) -> tuple[float, float]:
    box = page.locator("#viewer-3d iframe").bounding_box()
    assert box is not None
    return box["width"], box["height"]


def sent_size(page: Page) -> tuple[int, int]:
    """The /size/WxH the page put in its view's websocket URL."""
    src = urllib.parse.unquote(page.locator("#viewer-3d iframe").get_attribute("src") or "")
    found = re.search(r"/size/(\d+)x(\d+)", src)
    assert found, src
    return int(found[1]), int(found[2])


def panel(view: FrameLocator) -> Rect:
    """The control panel's box in the view: the smallest element holding its label and its folded controls."""
    box = view.locator("body").evaluate(
        """(body, folder) => {
            const walker = document.createTreeWalker(body, NodeFilter.SHOW_TEXT);
            const texts = [];
            while (walker.nextNode()) texts.push(walker.currentNode);
            const holder = (test) => texts.find(n => test(n.nodeValue.trim()))?.parentElement;
            const label = holder(t => / · view$/.test(t));
            const controls = holder(t => t === folder);
            let node = label;
            while (node && !node.contains(controls)) node = node.parentElement;
            const r = node.getBoundingClientRect();
            return [r.left, r.top, r.right, r.bottom];
        }""",
        FOLDER,
    )
    return Rect(*box)


def settled_panel(view: FrameLocator) -> Rect:
    """The panel's box once it stays put (viser lays it out again after the canvas is resized)."""
    seen: list[Rect] = []

    def same_twice() -> Rect | None:
        seen.append(panel(view))
        time.sleep(0.1)
        return seen[-1] if len(seen) > 1 and seen[-1] == seen[-2] else None

    return until(same_twice, timeout_s=VIEW_WAIT_S)


def measured_text(view: FrameLocator, texts: list[str]) -> dict[str, tuple[float, float]]:
    """Width and line height (ascent + descent) of each text in the labels' font, as Chromium measures it."""
    sizes = view.locator("body").evaluate(
        """(body, [texts, font]) => {
            const ctx = document.createElement("canvas").getContext("2d");
            ctx.font = font;
            return texts.map(t => { const m = ctx.measureText(t);
                                     return [m.width, m.fontBoundingBoxAscent + m.fontBoundingBoxDescent]; });
        }""",
        [texts, f"{LABEL_EM_PX}px {FONT_STACK}"],
    )
    return {text: (float(w), float(h)) for text, (w, h) in zip(texts, sizes, strict=True)}


def trial_signals(service: LiveService, run_id: int, k: int) -> TrialSignals:
    return TrialSignals.from_body(httpx.get(f"{service.url}/api/runs/{run_id}/trials/{k}", timeout=30).json())


def check_screen(service: LiveService, page: Page, view: FrameLocator, run: dict, trial: int, *, framed: bool) -> None:
    """The panel clear of the gantry and of every label; the labels disjoint, on the canvas, clear of the error
    label along the trial's path. framed: the canvas is the one the view framed its camera for."""
    width, height = canvas_size(page)
    camera = browser_camera(view_state(service, page), width, height)
    if framed:
        planned = frame(*sent_size(page))
        seen: dict[int, tuple] = {}  # the last camera position each view (a reload is another view) reported

        def framed_camera() -> Camera | None:
            """The browser's camera once it reports the framed one (under load its first reports can be the
            initial camera's, before it applied the view's)."""
            state = view_state(service, page)
            now = browser_camera(state, width, height)
            seen[state["view"]] = now.position
            return now if np.allclose(now.position, planned.position, atol=1e-3) else None

        try:
            camera = until(framed_camera, timeout_s=VIEW_WAIT_S)
        except AssertionError as exc:
            src = page.locator("#viewer-3d iframe").get_attribute("src")
            said = f"framed for {sent_size(page)} at {planned.position}; seen by view {seen}; {src}"
            raise AssertionError(f"{exc}: {said}") from None
        np.testing.assert_allclose(camera.look_at, planned.look_at, atol=1e-3)
        assert camera.fov == pytest.approx(planned.fov)
    covered = settled_panel(view)
    gantry = Rect.around(camera.project(layout.RIG_CORNERS))
    assert gantry.inside(camera.canvas), (gantry, camera.canvas)
    assert not gantry.overlaps(covered), (gantry, covered)

    tip = layout.tip_positions(trial_signals(service, run["id"], trial).y)
    # the anchors the view chose: its own placement, for the canvas it framed (the camera is the browser's)
    placed = place_labels(Camera(camera.position, camera.look_at, camera.fov, *sent_size(page), up=camera.up), tip)
    sizes = measured_text(view, [p.label.text for p in placed] + [ERROR_TEXT])
    for text, (w, h) in sizes.items():
        bound_w, bound_h = text_size(text)
        assert w <= bound_w and h <= bound_h, (text, (w, h), (bound_w, bound_h))  # the view's estimate bounds them
    rects = {p.label.text: label_rect(camera.project([p.at])[0], p.anchor, sizes[p.label.text]) for p in placed}
    errors = [label_rect(point, ERROR_ANCHOR, sizes[ERROR_TEXT]) for point in camera.project(tip + ERROR_OFFSET)]
    for name, rect in rects.items():
        assert rect.inside(camera.canvas) and not rect.overlaps(covered), (name, rect, covered)
        assert not any(rect.overlaps(e) for e in errors), name
        assert not [other for other, r in rects.items() if other != name and rect.overlaps(r)], (name, rects)


def screenshot(page: Page, name: str) -> str:
    """The view's iframe into test-artifacts/NAME.png; the path."""
    path = str(ARTIFACTS / f"{name}.png")
    page.locator("#viewer-3d iframe").screenshot(path=path)
    return path


def drawn(page: Page, name: str, hue: str, at_least: int) -> str:
    """The view's screenshot (`screenshot`) once more than `at_least` of its pixels are `hue`: the browser has
    drawn what the view sent (it renders the scene some frames after the trial's messages arrive); an
    AssertionError with the counts seen after VIEW_WAIT_S."""
    counts: list[int] = []

    def enough() -> str | None:
        path = screenshot(page, name)
        counts.append(coloured_pixels(path, hue))
        return path if counts[-1] > at_least else None

    try:
        return until(enough, timeout_s=VIEW_WAIT_S)
    except AssertionError:
        raise AssertionError(f"the view drew at most {max(counts)} {hue} pixels (counts seen: {counts})") from None


HUES: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]] = {
    "amber": lambda r, g, b: (r > 150) & (g > 0.72 * r) & (b < 60),  # the marks' amber: r, g high, b low
    "cyan": lambda r, g, b: (r < 70) & (g > 140) & (b > 190),  # the marks' cyan: r low, g, b high
    "green": lambda r, g, b: (r < 90) & (g > 130) & (b < 130) & (g > r + 50),  # the reference path (40, 160, 90)
}


def coloured_pixels(path: str, hue: str) -> int:
    """How many pixels of the screenshot are of `hue` (HUES)."""
    rgb = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return int(HUES[hue](rgb[..., 0], rgb[..., 1], rgb[..., 2]).sum())


@at_both_sizes
def test_the_panel_clears_the_gantry_and_the_labels_do_not_overlap(page: Page, service, runs, console_errors):
    run = runs["rig"]
    open_dashboard(page, service, f"?view=run&run={run['id']}&trial=1&play=0&3d=1")
    view = the_view(page)
    wait_view(service, page, trial=1)
    width, _ = canvas_size(page)
    assert abs(sent_size(page)[0] - width) <= 1
    expect(view.get_by_text(PANEL_LABEL).first).to_have_text(f"Trial 1 of {RIG_SPEC['trials']} · view")
    check_screen(service, page, view, run, 1, framed=True)
    drawn(page, f"view-embedded-{size_of(page)}", "green", 200)  # the trial's reference path: drawn

    page.locator("#viewer-fullscreen").click()
    page.wait_for_function("() => document.fullscreenElement?.id === 'viewer-3d'")
    full = page.viewport_size
    until(lambda: view.locator("body").evaluate("() => [innerWidth, innerHeight]") == [full["width"], full["height"]])
    check_screen(service, page, view, run, 1, framed=False)
    screenshot(page, f"view-fullscreen-{size_of(page)}")
    page.evaluate("document.exitFullscreen()")
    page.wait_for_function("() => !document.fullscreenElement")


@at_narrow  # the smaller view: the smaller dots
def test_friction_and_saturation_are_marked_in_the_motion(page: Page, service, runs, console_errors):
    run = runs["rig"]
    rigs = Rigs.of(run["spec"])
    open_dashboard(page, service, f"?view=run&run={run['id']}&trial=1&play=0&3d=1")
    view = the_view(page)
    wait_view(service, page, trial=1)
    first = Bites.of(trial_signals(service, run["id"], 1), rigs)
    # trial 1: friction holds the axes before learning pushes through it, and the drive never meets its limit
    # (so amber pixels in a later screenshot are the later trial's)
    assert int(first.stalled.any(axis=1).sum()) > 50 and not first.saturated.any()
    drawn(page, f"view-stalls-{size_of(page)}", "cyan", 100)  # the dots where friction held an axis

    last = RIG_SPEC["trials"]
    page.locator("#trial-slider").fill(str(last))
    wait_view(service, page, trial=last)
    bites = Bites.of(trial_signals(service, run["id"], last), rigs)
    saturated = int(bites.saturated.any(axis=1).sum())
    assert saturated > 0
    drawn(page, f"view-saturation-{size_of(page)}", "amber", 10)  # the dots where the drive was at its limit

    view.get_by_text(FOLDER).click()
    legend = view.get_by_text(re.compile("amber carriage and dots"))
    expect(legend).to_contain_text(f"X ±1.7, Y ±4.6), {saturated} samples")
    stalls = int(bites.stalled.any(axis=1).sum())
    expect(view.get_by_text(re.compile("friction holds an axis"))).to_contain_text(f"{stalls} samples")


@at_narrow
def test_a_plain_run_has_no_marks(page: Page, service, runs, console_errors):
    open_dashboard(page, service, f"?view=run&run={runs['plain']['id']}&trial=1&play=0&3d=1")
    view = the_view(page)
    wait_view(service, page, trial=1)
    shot = drawn(page, "view-plain", "green", 200)  # the trial's reference path is drawn: so would its marks be
    assert coloured_pixels(shot, "cyan") < 5 and coloured_pixels(shot, "amber") < 5
    view.get_by_text(FOLDER).click()
    expect(view.get_by_text("Speed", exact=True)).to_be_visible()
    expect(view.get_by_text(re.compile("amber carriage and dots"))).to_have_count(0)


@pytest.fixture(scope="module", autouse=True)
def _artifacts() -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
