"""Where scene points and labels land on the view's canvas, as viser's client (three.js) draws them.

A perspective camera at `position` looking at `look_at`, `up` the world's up, vertical field of view `fov`
(radians), on a canvas `width` x `height` CSS pixels. With f the unit view direction, r = f x up / |f x up|
and u = r x f, a point p at d = p - position has depth z = d.f and lands at

    px = width  (1 + (d.r) / (z tan(fov/2) aspect)) / 2        aspect = width / height
    py = height (1 - (d.u) / (z tan(fov/2))) / 2                (pixels, y down)

viser's labels (font_size_mode "screen") are billboards of a constant on-screen size: an em of
LABEL_EM_PX CSS pixels, a line of text as high as the font's ascent + descent, and a background padded by
0.2 lines (its client's label/labelLayout.ts); the anchor names which point of the padded box sits at the
label's position.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]
Anchor = Literal[
    "top-left",
    "top-center",
    "top-right",
    "center-left",
    "center-center",
    "center-right",
    "bottom-left",
    "bottom-center",
    "bottom-right",
]
"""Which point of a label's box sits at its position (viser's `add_label(anchor=...)`)."""

LABEL_EM_PX = 12.0
"""CSS pixels of a label's em at font_screen_scale 1 (viser's SCREEN_EM_CSS_PX)."""
LABEL_LINE_EM = 1.25
"""A line's height (ascent + descent), in ems: at least that of the sans-serif faces browsers pick."""
LABEL_ADVANCE_EM = 0.66
"""An upper bound on a character's advance, in ems, for labels measured without a browser."""
LABEL_PADDING = 0.2
"""The label background's padding, in lines (viser's BACKGROUND_PADDING_FRACTION)."""


@dataclasses.dataclass(frozen=True)
class Rect:
    """A screen rectangle in CSS pixels, x right, y down."""

    left: float
    top: float
    right: float
    bottom: float

    def overlaps(self, other: Rect) -> bool:
        """Whether the two share any pixel area (touching edges do not)."""
        return (
            self.left < other.right and other.left < self.right and self.top < other.bottom and other.top < self.bottom
        )

    def inside(self, other: Rect) -> bool:
        """Whether this rectangle lies within `other`."""
        return (
            self.left >= other.left
            and self.right <= other.right
            and self.top >= other.top
            and self.bottom <= other.bottom
        )

    @classmethod
    def around(cls, points: Vec) -> Rect:
        """The smallest rectangle holding the (N, 2) pixel points."""
        return cls(*(float(v) for v in (*points.min(axis=0), *points.max(axis=0))))


@dataclasses.dataclass(frozen=True)
class Camera:
    """A perspective camera on a canvas; `project` maps scene points to canvas pixels."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    fov: float
    width: float
    height: float
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def _basis(self) -> tuple[Vec, Vec, Vec]:
        forward = np.subtract(self.look_at, self.position)
        forward = forward / np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right = right / np.linalg.norm(right)
        return forward, right, np.cross(right, forward)

    def project(self, points: Sequence[Sequence[float]] | Vec) -> Vec:
        """(N, 3) scene points -> (N, 2) canvas pixels; ValueError for a point behind the camera."""
        d = np.atleast_2d(np.asarray(points, dtype=np.float64)) - np.asarray(self.position)
        forward, right, up = self._basis()
        depth = d @ forward
        if np.any(depth <= 0):
            raise ValueError("a point lies behind the camera")
        t = math.tan(self.fov / 2)
        x = self.width * (1 + (d @ right) / (depth * t * self.width / self.height)) / 2
        y = self.height * (1 - (d @ up) / (depth * t)) / 2
        return np.stack([x, y], axis=1)

    @property
    def canvas(self) -> Rect:
        """The whole canvas."""
        return Rect(0.0, 0.0, self.width, self.height)


def text_size(
    text: str, *, advance_em: float = LABEL_ADVANCE_EM, line_em: float = LABEL_LINE_EM
) -> tuple[float, float]:
    """Width and height in CSS pixels of a label's text (one line), from per-character bounds in ems."""
    return len(text) * advance_em * LABEL_EM_PX, line_em * LABEL_EM_PX


def label_rect(anchor_px: Sequence[float], anchor: Anchor, size: tuple[float, float]) -> Rect:
    """The padded background of a label whose `anchor` point ("top-left", "center-center", ...) is at
    `anchor_px`, its text `size` (width, height) CSS pixels (viser's labelLayout.ts, y down here)."""
    width, height = size
    pad = LABEL_PADDING * height
    vertical, horizontal = anchor.split("-")
    x, y = float(anchor_px[0]), float(anchor_px[1])
    left = {"left": x, "center": x - (width + pad) / 2, "right": x - width - pad}[horizontal]
    top = {"top": y, "center": y - (height + pad) / 2, "bottom": y - height - pad}[vertical]
    return Rect(left, top, left + width + pad, top + height + pad)
