"""The shared, static part of the scene, built once per server: its light, frame, rails, stations, the axis
triad."""

from __future__ import annotations

import viser

from . import layout as L
from .placement import TRIAD

ALUMINIUM = (178, 182, 190)
STEEL = (96, 100, 110)
TIMBER = (196, 164, 116)
BELT_BED = (70, 72, 80)
SKY, GROUND = (255, 255, 255), (120, 120, 130)
HEMISPHERE_INTENSITY = 2.5
"""With viser's two default directional lights, about as bright as its default environment map (an HDR image)."""


def build_static_scene(scene: viser.SceneApi) -> None:
    """Add the parts that never move to a server-wide scene (every client sees them)."""
    _light(scene)
    scene.add_grid(
        "/ground",
        width=2.0,
        height=2.0,
        cell_size=0.1,
        section_size=0.5,
        plane="xy",
        cell_color=(218, 218, 222),
        section_color=(176, 176, 184),
    )
    scene.add_frame("/gantry", show_axes=False)
    _frame(scene)
    _pick_station(scene)
    _conveyor_bed(scene)
    _axis_triad(scene)


def _light(scene: viser.SceneApi) -> None:
    """A hemisphere light instead of viser's default environment map. A browser without a GPU (a lab PC, a
    virtual machine, a remote desktop: software WebGL) took 3.4 s and 6 CPU-s to prefilter that map for the
    view's first frame; the hemisphere costs nothing up front and the boxes look much the same."""
    scene.configure_environment_map(None)
    scene.add_light_hemisphere("/light/sky", sky_color=SKY, ground_color=GROUND, intensity=HEMISPHERE_INTENSITY)


def _frame(scene: viser.SceneApi) -> None:
    """Four posts, a base, and the two X rails on top."""
    x_end = L.RAIL_LENGTH / 2 - 0.02
    for i, (x, y) in enumerate((sx * x_end, sy * L.RAIL_Y) for sx in (-1, 1) for sy in (-1, 1)):
        scene.add_box(
            f"/gantry/posts/p{i}",
            color=ALUMINIUM,
            dimensions=(0.05, 0.05, L.POST_HEIGHT - 0.02),
            position=(x, y, (L.POST_HEIGHT - 0.02) / 2),
        )
    for side, y in (("left", -L.RAIL_Y), ("right", L.RAIL_Y)):
        scene.add_box(
            f"/gantry/rails/{side}",
            color=STEEL,
            dimensions=(L.RAIL_LENGTH, 0.045, 0.04),
            position=(0.0, y, L.POST_HEIGHT),
        )
        scene.add_box(
            f"/gantry/base/{side}",
            color=ALUMINIUM,
            dimensions=(L.RAIL_LENGTH, 0.04, 0.04),
            position=(0.0, y, 0.02),
        )
    for end, x in (("back", -x_end), ("front", x_end)):
        scene.add_box(
            f"/gantry/base/{end}",
            color=ALUMINIUM,
            dimensions=(0.04, 2 * L.RAIL_Y, 0.04),
            position=(x, 0.0, 0.02),
        )


def _pick_station(scene: viser.SceneApi) -> None:
    """The pedestal the payload is collected from."""
    scene.add_box(
        "/pick_station",
        color=TIMBER,
        dimensions=(0.08, 0.08, L.WORK_HEIGHT),
        position=(L.PICK_XY[0], L.PICK_XY[1], L.WORK_HEIGHT / 2),
    )


def _conveyor_bed(scene: viser.SceneApi) -> None:
    """The conveyor's bed and legs; its moving belt is per client (see rig.Conveyor)."""
    x = L.PLACE_XY[0]
    scene.add_box(
        "/conveyor/bed",
        color=BELT_BED,
        dimensions=(L.CONVEYOR_WIDTH + 0.02, L.CONVEYOR_LENGTH, 0.03),
        position=(x, 0.0, L.WORK_HEIGHT - 0.02),
    )
    for i, y in enumerate((-0.6, 0.6)):
        scene.add_box(
            f"/conveyor/legs/l{i}",
            color=STEEL,
            dimensions=(0.03, 0.03, L.WORK_HEIGHT - 0.03),
            position=(x, y, (L.WORK_HEIGHT - 0.03) / 2),
        )


def _axis_triad(scene: viser.SceneApi) -> None:
    """A small triad at the back corner; its axis names, like the stations' names, are each client's own
    (placed for its canvas: placement.py)."""
    scene.add_frame("/labels/triad", axes_length=0.24, axes_radius=0.006, position=TRIAD)
