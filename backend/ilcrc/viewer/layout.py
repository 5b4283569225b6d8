"""The rig's proportions in the scene and the map from axis displacements to scene positions.

Scene frame: metres, +z up, the gantry's X axis along scene x, its Y axis along scene y.
Z is the carriage's plunge, positive downwards: its two 10 mm strokes are the pick (0.5 s)
and the place (1.5 s).

The pick-and-place references move the axes by only a few centimetres (X 3.6 cm, Y 15 cm,
Z 1 cm), so each axis is magnified by its own gain before it moves a part of a roughly
1 m lab gantry:

    tip = HOME + GAIN * (x, y, -z)        GAIN = (8, 3, 6)

The gains apply to the reference and to the actual output alike, so tracking errors are
magnified in the same ratio as the motion; the error label reports the true, unscaled error.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]

GAIN: Vec = np.array([8.0, 3.0, 6.0])
"""Scene metres per metre of axis travel (X, Y, Z)."""

HOME: Vec = np.array([-0.15, -0.22, 0.32])
"""Scene position of the gripper's tool point with every axis at 0."""

POST_HEIGHT = 0.72
RAIL_Y = 0.36
RAIL_LENGTH = 0.84
BRIDGE_Z = 0.765
"""Height of the bridge's centre line, resting on the X rails."""

PAYLOAD_SIZE = 0.05
WORK_HEIGHT = 0.21
"""Top of the pick station and surface of the conveyor belt."""

PICK_AXES: Vec = np.array([0.0120, 0.0714])
PLACE_AXES: Vec = np.array([0.0261, 0.0714])
"""X, Y of the default reference at its pick (0.5 s) and place (1.5 s) instants."""

CONVEYOR_LENGTH = 1.40
CONVEYOR_WIDTH = 0.10
BELT_SPEED = 0.25
"""Metres per second of scene time, towards scene -y."""
SLAT_PITCH = 0.08


def tip_positions(axes: Vec) -> Vec:
    """Scene positions of the tool point.

    axes : (N, 3) array of X, Y, Z displacements in metres -> (N, 3) scene positions.
    """
    axes = np.asarray(axes, dtype=np.float64)
    if axes.ndim != 2 or axes.shape[1] != 3:
        raise ValueError(f"axes must have shape (N, 3); got {axes.shape}")
    return HOME + GAIN * axes * np.array([1.0, 1.0, -1.0])


def station_xy(axes_xy: Vec) -> Vec:
    """Scene x, y above which the tool point is when the axes are at axes_xy."""
    return HOME[:2] + GAIN[:2] * axes_xy


PICK_XY: Vec = station_xy(PICK_AXES)
PLACE_XY: Vec = station_xy(PLACE_AXES)


def handover_samples(z_reference: Vec) -> tuple[int, int]:
    """Samples of the pick and the place: the deepest Z reference in each half of the trial."""
    half = len(z_reference) // 2
    if half == 0:
        raise ValueError("a trial needs at least two samples")
    return int(np.argmax(z_reference[:half])), half + int(np.argmax(z_reference[half:]))


def payload_positions(tip: Vec, pick: int, place: int, dt: float) -> Vec:
    """Scene centre of the payload at every sample.

    Waits on the pick station until `pick`, hangs under the tool point until `place`,
    then rides the conveyor (towards -y at BELT_SPEED) and stops at the belt's end.
    """
    n = len(tip)
    rest_z = WORK_HEIGHT + PAYLOAD_SIZE / 2
    out = np.empty((n, 3))
    out[:pick] = (PICK_XY[0], PICK_XY[1], rest_z)
    out[pick:place] = tip[pick:place] - (0.0, 0.0, PAYLOAD_SIZE / 2)
    travel = BELT_SPEED * dt * np.arange(n - place)
    belt_end = -CONVEYOR_LENGTH / 2 + PAYLOAD_SIZE / 2
    out[place:, 0] = tip[place, 0]
    out[place:, 1] = np.maximum(tip[place, 1] - travel, belt_end)
    out[place:, 2] = rest_z
    return out


def belt_offsets(n: int, dt: float) -> Vec:
    """Scene y offset of the belt's slats at every sample (they repeat every SLAT_PITCH)."""
    return -np.mod(BELT_SPEED * dt * np.arange(n), SLAT_PITCH)


def _box_corners(low: tuple[float, float, float], high: tuple[float, float, float]) -> Vec:
    return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])


RIG_CORNERS: Vec = np.vstack(
    [
        _box_corners((-RAIL_LENGTH / 2, -RAIL_Y - 0.04, 0.0), (RAIL_LENGTH / 2, RAIL_Y + 0.04, BRIDGE_Z + 0.03)),
        _box_corners(
            (PLACE_XY[0] - CONVEYOR_WIDTH / 2 - 0.01, -CONVEYOR_LENGTH / 2, 0.0),
            (PLACE_XY[0] + CONVEYOR_WIDTH / 2 + 0.01, CONVEYOR_LENGTH / 2, WORK_HEIGHT),
        ),
        _box_corners((HOME[0] - 0.06, HOME[1] - 0.06, 0.0), (HOME[0] + 0.36, HOME[1] + 0.51, HOME[2] + 0.55)),
    ]
)
"""Corners of boxes around the rig: the frame with the bridge on it, the conveyor, and the space the
gripper's column sweeps (its top 0.55 m above the tool point; the default reference's travel, magnified).
Their projection bounds the gantry on screen."""
