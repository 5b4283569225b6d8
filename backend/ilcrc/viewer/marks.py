"""Where the rig's friction and saturation bite in a trial (issue 18), from the trial's stored u, y, r and
the run's spec: nothing beyond what the store keeps.

The stored u is the drive's input (the controller's command); the drive gives clip(u, -limit, limit)
(engine/rig/kernel.py), so the drive sits at its limit exactly where

    |u(i)| >= limit (1 - SATURATION_RTOL)                                       (saturated)

Friction holds an axis where the drive cannot beat it and the axis barely moves while its reference moves:

    |clip(u(i))| <= coulomb + viscous |v(i)|,  AT_REST < |v(i)| < STALL_FRACTION |r'(i)|,
    |r'(i)| > MOVING_FRACTION max |r'|                                          (stalled)

v and r' the backward differences of y and r over dt (0 at the first sample), as the kernel's friction
reads the velocity; below AT_REST the kernel's friction is off (its model has no stiction), so an axis at
rest is not marked. An axis without the effect is never marked.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from ilcrc.engine.problem import resolve
from ilcrc.engine.rig.kernel import AT_REST
from ilcrc.engine.rig.spec import RigSpec
from ilcrc.engine.spec import RunSpec

from .signals import AXES, TrialSignals

Mask = npt.NDArray[np.bool_]

SATURATION_RTOL = 1e-9
STALL_FRACTION = 0.2
MOVING_FRACTION = 0.02


def axis_rigs(spec: dict[str, Any]) -> dict[str, RigSpec]:
    """The rig effects of each axis of a run's stored spec (axes without any are left out)."""
    return {problem.name: problem.rig for problem in resolve(RunSpec.model_validate(spec)) if problem.rig is not None}


def _velocity(x: npt.NDArray[np.float64], dt: float) -> npt.NDArray[np.float64]:
    return np.diff(x, axis=0, prepend=x[:1]) / dt


@dataclasses.dataclass(frozen=True)
class Bites:
    """saturated, stalled : (N, 3) masks, columns X, Y, Z; limits : the saturation limit per axis (or None)."""

    saturated: Mask
    stalled: Mask
    limits: tuple[float | None, float | None, float | None]

    @property
    def any(self) -> bool:
        """Whether anything bites in the trial."""
        return bool(self.saturated.any() or self.stalled.any())

    @classmethod
    def none(cls, samples: int) -> Bites:
        """A trial where nothing bites (a run without friction or saturation)."""
        empty = np.zeros((samples, 3), dtype=bool)
        return cls(saturated=empty, stalled=empty, limits=(None, None, None))

    @classmethod
    def of(cls, signals: TrialSignals, rigs: Mapping[str, RigSpec]) -> Bites:
        """Where the saturation and the friction of `rigs` (by axis name) bite in the trial `signals`."""
        saturated = np.zeros((signals.samples, 3), dtype=bool)
        stalled = np.zeros((signals.samples, 3), dtype=bool)
        limits: list[float | None] = [None, None, None]
        v, r_dot = _velocity(signals.y, signals.dt), _velocity(signals.r, signals.dt)
        for i, name in enumerate(AXES):
            rig = rigs.get(name)
            if rig is None:
                continue
            u = signals.u[:, i]
            if rig.saturation is not None:
                limits[i] = rig.saturation.limit
                saturated[:, i] = np.abs(u) >= rig.saturation.limit * (1 - SATURATION_RTOL)
                u = np.clip(u, -rig.saturation.limit, rig.saturation.limit)
            if rig.friction is not None:
                speed, ref_speed = np.abs(v[:, i]), np.abs(r_dot[:, i])
                held = np.abs(u) <= rig.friction.coulomb + rig.friction.viscous * speed
                moving = ref_speed > MOVING_FRACTION * ref_speed.max()
                stalled[:, i] = held & moving & (speed > AT_REST) & (speed < STALL_FRACTION * ref_speed)
        return cls(saturated=saturated, stalled=stalled, limits=(limits[0], limits[1], limits[2]))
