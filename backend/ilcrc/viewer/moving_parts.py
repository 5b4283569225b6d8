"""The moving parts, one set per client: gantry (and its ghost), belt, payload, paths, error label, and the
marks of where the rig's saturation and friction bite (marks.py).

Geometry is sent once, when a client connects (paths: when a trial is loaded); playback then
only moves node poses and changes the label's text.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import viser

from . import layout as L
from .placement import ERROR_ANCHOR, ERROR_OFFSET

BRIDGE_BLUE = (52, 101, 164)
CARRIAGE_GREY = (70, 74, 84)
GRIPPER_ORANGE = (232, 140, 36)
PAYLOAD_RED = (204, 62, 52)
BELT_BLACK = (34, 35, 40)
SLAT_GREY = (120, 122, 132)
REFERENCE_COLOUR = (40, 160, 90)
ACTUAL_COLOUR = (220, 60, 140)
GHOST_COLOUR = (150, 170, 210)
SATURATED_AMBER = (255, 204, 0)
"""The carriage while the drive sits at its limit, and the dots where it did (no other part is this yellow)."""
STALLED_CYAN = (0, 200, 255)
"""The ball at the tool point while friction holds an axis, and the dots where it did."""


class Gantry:
    """Bridge (X), carriage (Y) and gripper (Z) under `root`, e.g. /gantry/bridge/carriage/gripper.

    The gripper's frame origin is the tool point, so `move(tip)` places the tool point there.
    A ghost passes `opacity` and `color`; its boxes are inflated a little so that it never
    coincides with the solid gantry's faces.
    """

    def __init__(
        self,
        scene: viser.SceneApi,
        root: str,
        *,
        color: tuple[int, int, int] | None = None,
        opacity: float | None = None,
        visible: bool = True,
    ) -> None:
        grow = 0.006 if opacity is not None else 0.0

        def box(name: str, dims: Sequence[float], colour: tuple[int, int, int], at: Sequence[float]) -> viser.BoxHandle:
            return scene.add_box(
                name,
                color=color or colour,
                dimensions=np.asarray(dims, dtype=float) + grow,
                position=np.asarray(at, dtype=float),
                opacity=opacity,
                cast_shadow=opacity is None,
            )

        self.bridge = scene.add_frame(f"{root}/bridge", show_axes=False, visible=visible)
        box(f"{root}/bridge/beam", (0.06, 2 * L.RAIL_Y + 0.06, 0.05), BRIDGE_BLUE, (0, 0, 0))
        for side, y in (("left", -L.RAIL_Y), ("right", L.RAIL_Y)):
            box(f"{root}/bridge/truck_{side}", (0.14, 0.07, 0.06), BRIDGE_BLUE, (0, y, 0))
        self.carriage = scene.add_frame(f"{root}/bridge/carriage", show_axes=False)
        self.plate = box(f"{root}/bridge/carriage/plate", (0.12, 0.12, 0.10), CARRIAGE_GREY, (0, 0, 0))
        self.gripper = scene.add_frame(f"{root}/bridge/carriage/gripper", show_axes=False)
        g = f"{root}/bridge/carriage/gripper"
        box(f"{g}/column", (0.04, 0.04, 0.50), GRIPPER_ORANGE, (0, 0, 0.295))
        box(f"{g}/head", (0.08, 0.07, 0.03), CARRIAGE_GREY, (0, 0, 0.03))
        for side, x in (("a", -0.031), ("b", 0.031)):
            box(f"{g}/finger_{side}", (0.01, 0.03, 0.045), CARRIAGE_GREY, (x, 0, -0.01))

    def move(self, tip: np.ndarray) -> None:
        """Put the tool point at scene position tip (3,)."""
        self.bridge.position = (float(tip[0]), 0.0, L.BRIDGE_Z)
        self.carriage.position = (0.0, float(tip[1]), 0.0)
        self.gripper.position = (0.0, 0.0, float(tip[2]) - L.BRIDGE_Z)

    @property
    def visible(self) -> bool:
        """Whether the whole gantry is shown."""
        return self.bridge.visible

    @visible.setter
    def visible(self, value: bool) -> None:
        self.bridge.visible = value


class Conveyor:
    """The belt's moving surface: slats under /conveyor/belt, shifted along y each frame."""

    def __init__(self, scene: viser.SceneApi) -> None:
        x = L.PLACE_XY[0]
        scene.add_box(
            "/conveyor/surface",
            color=BELT_BLACK,
            dimensions=(L.CONVEYOR_WIDTH, L.CONVEYOR_LENGTH, 0.004),
            position=(x, 0.0, L.WORK_HEIGHT - 0.003),
        )
        self.belt = scene.add_frame("/conveyor/belt", show_axes=False, position=(x, 0.0, L.WORK_HEIGHT))
        count = int((L.CONVEYOR_LENGTH - L.SLAT_PITCH) / L.SLAT_PITCH)
        first = -L.CONVEYOR_LENGTH / 2 + L.SLAT_PITCH
        for i in range(count):
            scene.add_box(
                f"/conveyor/belt/slat{i:02d}",
                color=SLAT_GREY,
                dimensions=(L.CONVEYOR_WIDTH - 0.01, 0.012, 0.003),
                position=(0.0, first + i * L.SLAT_PITCH, 0.0),
                cast_shadow=False,
            )

    def shift(self, offset: float) -> None:
        """Move the slats by offset along y (within one pitch)."""
        self.belt.position = (L.PLACE_XY[0], float(offset), L.WORK_HEIGHT)


class Paths:
    """The reference path and the trial's actual path of the tool point, as two lines."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self._scene = scene

    def draw(self, reference: np.ndarray, actual: np.ndarray) -> None:
        """Replace both lines; reference, actual: (N, 3) scene positions."""
        for name, points, colour in (("reference", reference, REFERENCE_COLOUR), ("actual", actual, ACTUAL_COLOUR)):
            segments = np.stack([points[:-1], points[1:]], axis=1)
            self._scene.add_line_segments(
                f"/paths/{name}", points=segments, colors=colour, thickness=4.0, thickness_units="screen"
            )


class Marks:
    """Where the rig bites: the carriage amber while the drive is at its limit, a cyan ball at the tool point
    while friction holds an axis, and dots of both colours along the trial's actual path."""

    def __init__(self, scene: viser.SceneApi, gantry: Gantry) -> None:
        self._scene, self._gantry = scene, gantry
        self.saturated = False
        self.stall = scene.add_icosphere(
            "/gantry/bridge/carriage/gripper/stall", radius=0.028, color=STALLED_CYAN, visible=False
        )
        self._trails: list[viser.PointCloudHandle] = []

    def show(self, saturated: bool, stalled: bool) -> None:
        """Mark (or unmark) the current sample."""
        if saturated != self.saturated:
            self.saturated = saturated
            self._gantry.plate.color = SATURATED_AMBER if saturated else CARRIAGE_GREY
        if stalled != self.stall.visible:
            self.stall.visible = stalled

    def draw(self, actual: np.ndarray, saturated: np.ndarray, stalled: np.ndarray) -> None:
        """Replace the dots; actual: (N, 3) scene positions, saturated, stalled: (N,) masks."""
        for trail in self._trails:
            trail.remove()
        marks = (("saturated", saturated, SATURATED_AMBER, 0.05), ("stalled", stalled, STALLED_CYAN, 0.03))
        self._trails = [
            self._scene.add_point_cloud(
                f"/marks/{name}", points=actual[mask], colors=colour, point_size=size, point_shape="circle"
            )
            for name, mask, colour, size in marks  # the rare saturated samples (a few a trial) drawn larger
            if mask.any()
        ]


class MovingParts:
    """Everything a client's playback moves."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self.gantry = Gantry(scene, "/gantry")
        self.ghost = Gantry(scene, "/ghost", color=GHOST_COLOUR, opacity=0.3, visible=False)
        self.conveyor = Conveyor(scene)
        self.payload = scene.add_box(
            "/payload",
            color=PAYLOAD_RED,
            dimensions=(L.PAYLOAD_SIZE,) * 3,
            position=(L.PICK_XY[0], L.PICK_XY[1], L.WORK_HEIGHT + L.PAYLOAD_SIZE / 2),
        )
        self.error = scene.add_label(
            "/gantry/bridge/carriage/gripper/error", "", position=ERROR_OFFSET, anchor=ERROR_ANCHOR
        )
        self.paths = Paths(scene)
        self.marks = Marks(scene, self.gantry)
