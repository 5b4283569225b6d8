"""Where the rig's friction and saturation bite in a trial (issue 18), from the trial's stored u, y, r (and
RC's previous trial) and the run's spec: nothing beyond what the store keeps.

The drive, its saturation and the friction force are the engine's (`engine.rig.replay.drive`: delay-aware,
the first sample's velocity from ILC's reset error or RC's previous trial): the drive is at its limit where
its input u_pre(i) = u(i - delay) exceeds it (saturated). The view's own rule is the stall: friction holds
an axis where the drive cannot beat it and the axis barely moves while its reference moves,

    |u_a(i)| <= |f(i)|,  AT_REST < |v(i)| < STALL_FRACTION |r'(i)|,  |r'(i)| > MOVING_FRACTION max |r'|   (stalled)

u_a the drive's output, f the friction force, v the axis's velocity, r' the backward difference of r over dt
(0 at the first sample); below AT_REST the kernel's friction is off (its model has no stiction), so an axis
at rest is not marked. An axis without the effect is never marked.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import numpy.typing as npt

from ilcrc.engine.problem import AxisProblem, resolve
from ilcrc.engine.rig.kernel import AT_REST
from ilcrc.engine.rig.replay import drive
from ilcrc.engine.spec import RunSpec

from .signals import AXES, TrialSignals

Mask = npt.NDArray[np.bool_]

STALL_FRACTION = 0.2
MOVING_FRACTION = 0.02


@dataclasses.dataclass(frozen=True)
class Rigs:
    """The axes of a run's stored spec that have rig effects (`problem.resolve`, by axis name), and whether
    the run is ILC (each trial from the reset) or RC (each trial carrying on from the one before)."""

    problems: dict[str, AxisProblem]
    ilc: bool

    @classmethod
    def of(cls, spec: dict[str, Any]) -> Rigs:
        """A run's stored spec's rig effects; pydantic's ValidationError or the engine's errors (ValueErrors)
        for a spec this engine does not accept."""
        parsed = RunSpec.model_validate(spec)
        problems = {problem.name: problem for problem in resolve(parsed).axes if problem.rig is not None}
        return cls(problems=problems, ilc=parsed.scheme.mode == "ilc")

    @classmethod
    def none(cls) -> Rigs:
        """No rig effects (a spec the engine no longer accepts)."""
        return cls(problems={}, ilc=True)

    @property
    def marked(self) -> bool:
        """Whether some axis has friction or saturation, so that the view marks where they bite."""
        return any(p.rig is not None and (p.rig.saturation or p.rig.friction) for p in self.problems.values())

    def before(self, k: int) -> int | None:
        """The trial whose stored y and u the marks of trial k also need: RC's trial k - 1 (None for ILC and
        for trial 1)."""
        return None if self.ilc or k == 1 else k - 1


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
    def of(cls, signals: TrialSignals, rigs: Rigs, before: TrialSignals | None = None) -> Bites:
        """Where the saturation and the friction of `rigs` bite in the trial `signals` (channel 0 of each
        axis); `before` the trial `rigs.before(signals.trial)` names (RC), else None. ValueError if it is
        missing."""
        saturated = np.zeros((signals.samples, 3), dtype=bool)
        stalled = np.zeros((signals.samples, 3), dtype=bool)
        limits: list[float | None] = [None, None, None]
        r_dot = np.diff(signals.r, axis=0, prepend=signals.r[:1]) / signals.dt
        for i, name in enumerate(AXES):
            problem = rigs.problems.get(name)
            if problem is None or problem.rig is None:
                continue
            rig, column = problem.rig, slice(i, i + 1)
            last = None if before is None else (before.y[:, column], before.u[:, column])
            axis = drive(
                problem, signals.trials, signals.trial, signals.y[:, column], signals.u[:, column], last, ilc=rigs.ilc
            )
            if rig.saturation is not None and axis.saturated is not None:
                limits[i] = rig.saturation.limit
                saturated[:, i] = axis.saturated[:, 0]
            if axis.friction is not None:
                speed, ref_speed = np.abs(axis.velocity[:, 0]), np.abs(r_dot[:, i])
                held = np.abs(axis.output[:, 0]) <= np.abs(axis.friction[:, 0])
                moving = ref_speed > MOVING_FRACTION * ref_speed.max()
                stalled[:, i] = held & moving & (speed > AT_REST) & (speed < STALL_FRACTION * ref_speed)
        return cls(saturated=saturated, stalled=stalled, limits=(limits[0], limits[1], limits[2]))
