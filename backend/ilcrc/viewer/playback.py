"""Playback of one trial: what to show at each sample (precomputed), and the clock that picks the sample."""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from . import layout
from .marks import Bites
from .signals import TrialSignals

Array = npt.NDArray[np.float64]


@dataclasses.dataclass(frozen=True)
class Frames:
    """Scene poses of every sample of a trial, computed once when the trial is loaded.

    tip, ghost, payload : (N, 3) scene positions; belt : (N,) slat offsets;
    error_mm : (N,) Euclidean tracking error over X, Y, Z in millimetres (unscaled);
    bites : where the rig's saturation and friction bite (marks.py).
    """

    signals: TrialSignals
    reference: Array
    tip: Array
    ghost: Array
    payload: Array
    belt: Array
    error_mm: Array
    bites: Bites

    @classmethod
    def of(cls, signals: TrialSignals, first: TrialSignals, bites: Bites | None = None) -> Frames:
        """Frames of `signals`, with the ghost following `first` (trial 1 of the same run); `bites`: where
        the rig's effects bite (none if not given)."""
        if first.samples != signals.samples:
            raise ValueError(f"trial 1 has {first.samples} samples; trial {signals.trial} has {signals.samples}")
        tip = layout.tip_positions(signals.y)
        pick, place = layout.handover_samples(signals.r[:, 2])
        return cls(
            signals=signals,
            reference=layout.tip_positions(signals.r),
            tip=tip,
            ghost=layout.tip_positions(first.y),
            payload=layout.payload_positions(tip, pick, place, signals.dt),
            belt=layout.belt_offsets(signals.samples, signals.dt),
            error_mm=1e3 * np.linalg.norm(signals.e, axis=1),
            bites=bites if bites is not None else Bites.none(signals.samples),
        )


class Clock:
    """Trial time under play/pause, speed and loop; `advance` maps wall time to a sample."""

    SPEEDS = (0.25, 4.0)

    def __init__(self, samples: int, dt: float) -> None:
        self.samples, self.dt = samples, dt
        self.time = 0.0
        self.playing = True
        self.loop = True
        self._speed = 1.0

    @property
    def speed(self) -> float:
        """Trial seconds per wall second, within SPEEDS."""
        return self._speed

    @speed.setter
    def speed(self, value: float) -> None:
        low, high = self.SPEEDS
        if not low <= value <= high:
            raise ValueError(f"speed must be within {low}..{high}; got {value}")
        self._speed = value

    @property
    def sample(self) -> int:
        """The sample shown at the current time."""
        return min(int(self.time / self.dt), self.samples - 1)

    def advance(self, wall: float) -> int:
        """Move on by `wall` seconds of wall time (if playing) and return the sample to show."""
        if self.playing:
            duration = self.samples * self.dt
            self.time += wall * self._speed
            if self.time >= duration:
                if self.loop:
                    self.time %= duration
                else:
                    self.time = duration - self.dt
                    self.playing = False
        return self.sample

    def seek(self, sample: int) -> None:
        """Jump to the start of `sample`."""
        if not 0 <= sample < self.samples:
            raise ValueError(f"sample must be within 0..{self.samples - 1}; got {sample}")
        self.time = sample * self.dt
