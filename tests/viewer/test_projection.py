"""The view's screen geometry: projection.Camera against OpenGL's gluLookAt and gluPerspective matrices built
here from their definitions, the label boxes against viser's anchors, and the framing and label placement."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ilcrc.viewer import layout
from ilcrc.viewer.link import ViewRequest
from ilcrc.viewer.placement import frame, panel_rect, place_labels
from ilcrc.viewer.projection import Camera, Rect, label_rect


def opengl_pixels(camera: Camera, points: np.ndarray) -> np.ndarray:
    """gluLookAt, then gluPerspective (fovy, aspect), then the viewport transform (y flipped to CSS's down)."""
    eye, centre, up = (np.asarray(v, dtype=float) for v in (camera.position, camera.look_at, camera.up))
    f = (centre - eye) / np.linalg.norm(centre - eye)
    s = np.cross(f, up / np.linalg.norm(up))
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    g = 1 / np.tan(camera.fov / 2)
    near, far = 0.01, 100.0
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = g / (camera.width / camera.height), g
    proj[2, 2], proj[2, 3], proj[3, 2] = (far + near) / (near - far), 2 * far * near / (near - far), -1.0
    clip = (proj @ view @ np.c_[points, np.ones(len(points))].T).T
    ndc = clip[:, :2] / clip[:, 3:4]
    return np.c_[(ndc[:, 0] + 1) / 2 * camera.width, (1 - ndc[:, 1]) / 2 * camera.height]


@pytest.mark.parametrize("size", [(442, 420), (300, 420), (1440, 900)])
def test_the_projection_is_opengls(size: tuple[int, int]) -> None:
    camera = frame(*size)
    points = np.vstack([layout.RIG_CORNERS, np.random.default_rng(1).uniform(-0.5, 0.8, (50, 3))])
    np.testing.assert_allclose(camera.project(points), opengl_pixels(camera, points), rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(camera.project([camera.look_at])[0], (size[0] / 2, size[1] / 2), atol=1e-9)


def test_a_point_behind_the_camera_is_refused() -> None:
    camera = frame(800, 600)
    behind = 2 * np.asarray(camera.position) - np.asarray(camera.look_at)
    with pytest.raises(ValueError, match="behind"):
        camera.project([behind])


def test_a_labels_box_sits_on_its_anchor_as_vipers_does() -> None:
    w, h, pad = 50.0, 15.0, 3.0  # viser pads by 0.2 lines
    assert label_rect((100, 100), "top-left", (w, h)) == Rect(100, 100, 100 + w + pad, 100 + h + pad)
    assert label_rect((100, 100), "bottom-right", (w, h)) == Rect(100 - w - pad, 100 - h - pad, 100, 100)
    centred = label_rect((100, 100), "center-center", (w, h))
    assert (centred.left + centred.right) / 2 == 100 and (centred.top + centred.bottom) / 2 == 100


SIZES = list(itertools.product(range(280, 1700, 60), (360, 420, 600, 768, 900)))
"""Canvases from a phone's width to a wide screen (640x420 once found the conveyor's label on the pick's)."""


@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
def test_the_framed_rig_and_placed_labels_clear_the_panel_and_each_other(size: tuple[int, int]) -> None:
    camera = frame(*size)
    panel = panel_rect(*size)
    rig = Rect.around(camera.project(layout.RIG_CORNERS))
    assert rig.inside(camera.canvas) and not rig.overlaps(panel)
    tip = layout.tip_positions(np.zeros((3, 3)))
    placed = place_labels(camera, tip)
    for a, b in itertools.combinations(placed, 2):
        assert not a.rect.overlaps(b.rect), (a.label.text, b.label.text)
    assert all(p.rect.inside(camera.canvas) and not p.rect.overlaps(panel) for p in placed)


def test_the_page_gives_the_views_size_in_its_path() -> None:
    assert ViewRequest.parse("/run/3/trial/7/tab/a1/embed/1/size/442x420").size == (442, 420)
    assert ViewRequest.parse("/run/3/trial/7/size/0x420").size is None
    assert ViewRequest.parse("/run/3/trial/7/size/442").size is None
