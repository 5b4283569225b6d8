"""Where the view puts its camera and its world labels for a client's canvas (through `projection`).

The camera: the pose CAMERA_POSITION / CAMERA_LOOK_AT, backed off and lowered
until the rig's projected bounding box (`layout.RIG_CORNERS`) lies inside the canvas and clear of viser's
control panel (`panel_rect`), with the rig as large as that allows.

The labels: each world label has the scene points and the anchors it may take, in order of preference;
each takes the first whose screen rectangle (text sized by `projection.text_size`, an upper bound) is on
the canvas and overlaps neither a label placed before it, the control panel, nor the error label riding
with the tool point along the trial's path. tests/browser/test_view_screen.py checks the result with
the text sizes Chromium measures, from the camera the browser reports.
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from . import layout as L
from .projection import Anchor, Camera, Rect, Vec, label_rect, text_size

FOV = 75.0 * np.pi / 180.0
"""Vertical field of view the view sets (viser's default, radians)."""
CAMERA_POSITION = (0.62, -1.22, 0.88)
CAMERA_LOOK_AT = (0.0, 0.0, 0.36)
MOBILE_WIDTH_PX = 576
"""Below this canvas width viser 1.1.1's client shows its controls as a sheet at the bottom right (Mantine's
xs breakpoint, 36 em); at or above it, as a floating panel, which an embedded view floats to the bottom right
too (session.py)."""
SHEET_PX = (280.0, 100.0)
"""The sheet's width and height, header and the folded controls (20 em by about 93 px in Chromium)."""
FLOATING_PX = (340.0, 112.0)
"""The floating panel's width and height with its inset, header and the folded controls (320 by 92 px)."""
MARGIN_PX = 6.0

ERROR_TEXT = "e = 000.00 mm"
"""The widest text the error label shows in a trial (session.py's format, errors below a metre)."""
ERROR_OFFSET = (0.05, 0.0, 0.09)
"""The error label's position from the tool point (rig.py)."""
ERROR_ANCHOR: Anchor = "bottom-left"


@dataclasses.dataclass(frozen=True)
class WorldLabel:
    """A label that may sit at any of its scene points `spots`, with any of its `anchors` (the first of each
    preferred: points first, then anchors)."""

    name: str
    text: str
    spots: tuple[tuple[float, float, float], ...]
    anchors: tuple[Anchor, ...]


TRIAD = (-L.RAIL_LENGTH / 2 - 0.08, -L.RAIL_Y - 0.08, 0.0)
"""The axis triad's origin, at the frame's back corner."""
_BELT_SIDE = float(L.PLACE_XY[0]) + L.CONVEYOR_WIDTH
_PICK = (float(L.PICK_XY[0]), float(L.PICK_XY[1]))
LABELS = (
    WorldLabel(
        "/labels/x", "X axis", ((TRIAD[0] + 0.3, TRIAD[1], 0.0),), ("center-left", "top-center", "center-right")
    ),
    WorldLabel(
        "/labels/y", "Y axis", ((TRIAD[0], TRIAD[1] + 0.3, 0.0),), ("center-right", "top-center", "center-left")
    ),
    WorldLabel("/labels/z", "Z axis", ((TRIAD[0], TRIAD[1], 0.3),), ("center-right", "bottom-center", "center-left")),
    WorldLabel(
        "/labels/pick", "pick", ((*_PICK, 0.05), (*_PICK, 0.14)), ("center-center", "center-left", "center-right")
    ),
    WorldLabel(
        "/labels/conveyor",
        "conveyor",
        tuple((_BELT_SIDE, y, L.WORK_HEIGHT) for y in (-0.55, -0.4, 0.45, 0.6)),
        ("center-left", "bottom-center", "top-center", "center-right"),
    ),
)


@dataclasses.dataclass(frozen=True)
class PlacedLabel:
    """A world label at the spot and with the anchor it took, and its screen rectangle (estimated text size)."""

    label: WorldLabel
    at: tuple[float, float, float]
    anchor: Anchor
    rect: Rect


def panel_rect(width: float, height: float) -> Rect:
    """Where viser's control panel covers a canvas of width x height CSS pixels, at its bottom right (its
    header and the folded controls: the sheet below MOBILE_WIDTH_PX, else the floating panel)."""
    w, h = SHEET_PX if width < MOBILE_WIDTH_PX else FLOATING_PX
    return Rect(max(0.0, width - w), height - h, width, height)


def _pose(back: float, lift: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """CAMERA_POSITION backed off `back` times from CAMERA_LOOK_AT, both lowered by `lift` metres."""
    target = np.asarray(CAMERA_LOOK_AT) - (0.0, 0.0, lift)
    position = target + back * np.subtract(CAMERA_POSITION, CAMERA_LOOK_AT)
    x, y, z = (float(v) for v in position)
    tx, ty, tz = (float(v) for v in target)
    return (x, y, z), (tx, ty, tz)


def frame(width: float, height: float) -> Camera:
    """The initial camera for a canvas of width x height CSS pixels: the nearest pose (back-off 1 to 3, the
    look-at lowered by 0 to 0.5 m, which lifts the rig on screen) whose view of the rig and its labels'
    anchor points is inside the canvas's margin and clear of the control panel; the farthest if none is."""
    inner = Rect(MARGIN_PX, MARGIN_PX, width - MARGIN_PX, height - MARGIN_PX)
    panel = panel_rect(width, height)
    points = np.vstack([L.RIG_CORNERS, [label.spots[0] for label in LABELS]])
    camera = Camera(*_pose(3.0, 0.0), fov=FOV, width=width, height=height)
    for back, lift in itertools.product(np.arange(1.0, 3.0, 0.05), np.arange(0.0, 0.5, 0.02)):
        candidate = Camera(*_pose(float(back), float(lift)), fov=FOV, width=width, height=height)
        box = Rect.around(candidate.project(points))
        if box.inside(inner) and not box.overlaps(panel):
            return candidate
    return camera


def error_rects(camera: Camera, tip_path: Vec, text: str = ERROR_TEXT) -> list[Rect]:
    """The error label's rectangles with the tool point along `tip_path` (N, 3 scene positions)."""
    size = text_size(text)
    anchors = camera.project(np.asarray(tip_path) + ERROR_OFFSET)
    return [label_rect(point, ERROR_ANCHOR, size) for point in anchors]


def place_labels(camera: Camera, tip_path: Vec) -> list[PlacedLabel]:
    """Each world label at its first spot and anchor clear of the canvas edge, the labels before it, the
    control panel and the error label along `tip_path`; at its first if none is clear."""
    taken = [panel_rect(camera.width, camera.height), *error_rects(camera, tip_path)]
    placed: list[PlacedLabel] = []
    for label in LABELS:
        points = camera.project(label.spots)
        size = text_size(label.text)
        options = [
            PlacedLabel(label, at, anchor, label_rect(point, anchor, size))
            for at, point in zip(label.spots, points, strict=True)
            for anchor in label.anchors
        ]
        clear = [o for o in options if o.rect.inside(camera.canvas) and not any(o.rect.overlaps(t) for t in taken)]
        chosen = (clear or options)[0]
        placed.append(chosen)
        taken.append(chosen.rect)
    return placed
