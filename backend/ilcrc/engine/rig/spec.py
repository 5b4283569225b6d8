"""The rig effects of a spec (`"rig": {...}`, per axis or for the run): each effect is off unless given, and
given as `{}` it takes the default magnitude documented here and justified in docs/design.md ("Rig effects").

Units: u is the plant's input (the drive command, read as volts), y the axis position in metres, dt the
plant's sample time. Linear effects (random_disturbance, reset_error, delay, resonance, coloured_noise) keep
the loop linear; friction, saturation, rate_limit and quantisation make it nonlinear (stepped per sample).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "EFFECTS",
    "EFFECT_MODELS",
    "NONLINEAR",
    "ColouredNoise",
    "Delay",
    "Friction",
    "Quantisation",
    "RandomDisturbance",
    "RateLimit",
    "ResetError",
    "Resonance",
    "RigSpec",
    "Saturation",
]

NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


class _Effect(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class RandomDisturbance(_Effect):
    """Band-limited random input disturbance, new in every trial and period: white Gaussian noise through a
    2nd-order Butterworth low-pass at `bandwidth_hz`, scaled to standard deviation `std` (input units)."""

    std: NonNegative = 0.05
    bandwidth_hz: Positive = 5.0


class ResetError(_Effect):
    """ILC's return to the start leaves a random initial position (std m) and velocity (std m/s) in every
    trial; RC never resets, so it has none."""

    position_std: NonNegative = 1e-5
    velocity_std: NonNegative = 1e-4


class Friction(_Effect):
    """Input-referred friction force f = -(coulomb sign(v) + viscous v), v the axis velocity (backward
    difference of y; at rest below 1e-9 m/s, no Coulomb force): coulomb in input units, viscous in input
    units per m/s."""

    coulomb: NonNegative = 0.2
    viscous: NonNegative = 0.5


class Saturation(_Effect):
    """The drive's output is clipped to |u| <= limit (input units)."""

    limit: Positive = 10.0


class RateLimit(_Effect):
    """The drive's output changes by at most rate * dt a sample (rate in input units per second)."""

    rate: Positive = 200.0


class Quantisation(_Effect):
    """The encoder measures y in steps of `step` metres (round to the nearest count)."""

    step: Positive = 5e-6


class Delay(_Effect):
    """Extra computation delay: the controller's u reaches the drive `samples` samples later."""

    samples: Annotated[int, Field(ge=0)] = 1


class Resonance(_Effect):
    """An unmodelled lightly damped mode in series with the plant's input, w^2 / (s^2 + 2 zeta w s + w^2) with
    w = 2 pi frequency_hz, held by zero-order hold (unit gain at DC)."""

    frequency_hz: Positive = 35.0
    damping: Annotated[float, Field(gt=0, lt=1, allow_inf_nan=False)] = 0.05


class ColouredNoise(_Effect):
    """Low-frequency measurement noise beside the white `noise`: white Gaussian noise through a 1st-order
    low-pass at `bandwidth_hz`, scaled to standard deviation `std` (m)."""

    std: NonNegative = 5e-6
    bandwidth_hz: Positive = 1.0


NONLINEAR = ("friction", "saturation", "rate_limit", "quantisation")
"""The effects that need sample-by-sample stepping."""


class RigSpec(_Effect):
    """The effects of a real rig beside the model; each is off when absent. `seed` makes the random ones
    (random_disturbance, reset_error, coloured_noise) reproducible."""

    random_disturbance: RandomDisturbance | None = None
    reset_error: ResetError | None = None
    friction: Friction | None = None
    saturation: Saturation | None = None
    rate_limit: RateLimit | None = None
    quantisation: Quantisation | None = None
    delay: Delay | None = None
    resonance: Resonance | None = None
    coloured_noise: ColouredNoise | None = None
    seed: Annotated[int, Field(ge=0)] = 0

    @property
    def effects(self) -> tuple[str, ...]:
        """The names of the effects that are on."""
        return tuple(name for name in EFFECTS if getattr(self, name) is not None)

    @property
    def nonlinear(self) -> bool:
        return any(getattr(self, name) is not None for name in NONLINEAR)


EFFECT_MODELS: dict[str, type[_Effect]] = {
    "random_disturbance": RandomDisturbance,
    "reset_error": ResetError,
    "friction": Friction,
    "saturation": Saturation,
    "rate_limit": RateLimit,
    "quantisation": Quantisation,
    "delay": Delay,
    "resonance": Resonance,
    "coloured_noise": ColouredNoise,
}
"""Each effect's model, in the order of the spec."""
EFFECTS = tuple(EFFECT_MODELS)
