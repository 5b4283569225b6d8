"""The rig effects of a spec (`"rig": {...}`, per axis or for the run): each effect is off unless given, and
given as `{}` it takes the default magnitude documented here and justified in docs/design.md ("Rig effects").

Each effect is a record (`effect.Effect`: model, label, stream slot, known input) registered below in the
spec's order; the nine here are also RigSpec's typed fields, and an effect registered later is accepted by
RigSpec under its name as well (validated by its model, read as an attribute like the others).

Units: u is the plant's input (the drive command, read as volts), y the axis position in metres, dt the
plant's sample time. Linear effects (random_disturbance, reset_error, delay, resonance, coloured_noise) keep
the loop linear; friction, saturation, rate_limit and quantisation make it nonlinear (stepped per sample).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ModelWrapValidatorHandler, ValidationError, model_validator
from pydantic_core import InitErrorDetails

from . import signals
from .effect import Effect, register, registered

__all__ = [
    "BUILT_IN",
    "EFFECTS",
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
    (random_disturbance, reset_error, coloured_noise, and any registered one that draws) reproducible."""

    model_config = ConfigDict(extra="allow", strict=True, frozen=True)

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

    @model_validator(mode="wrap")
    @classmethod
    def _registered_effects(cls, data: Any, handler: ModelWrapValidatorHandler[RigSpec]) -> RigSpec:
        """An effect registered beyond the typed fields, validated by its model (its errors under its name); any
        other unknown name is refused as an extra input."""
        if not isinstance(data, dict):
            return handler(data)
        known = {effect.name: effect for effect in registered()}
        added, errors = {}, []
        for name in [name for name in data if name not in cls.model_fields]:
            if name not in known:
                errors.append(InitErrorDetails(type="extra_forbidden", loc=(name,), input=data[name]))
                continue
            try:
                added[name] = known[name].model.model_validate(data[name])
            except ValidationError as exc:
                errors += [
                    InitErrorDetails(type=e["type"], loc=(name, *e["loc"]), input=e["input"], ctx=e.get("ctx", {}))
                    for e in exc.errors()
                ]
        if errors:
            raise ValidationError.from_exception_data(cls.__name__, errors)
        spec = handler({name: value for name, value in data.items() if name in cls.model_fields})
        object.__setattr__(spec, "__pydantic_extra__", added)
        return spec

    def effect(self, name: str) -> Any:
        """The parameters of effect `name` (None when it is off), a typed field or a registered one."""
        return getattr(self, name) if name in type(self).model_fields else (self.model_extra or {}).get(name)

    @property
    def effects(self) -> tuple[str, ...]:
        """The names of the effects that are on, in the registry's order."""
        return tuple(effect.name for effect in registered() if self.effect(effect.name) is not None)

    @property
    def nonlinear(self) -> bool:
        return any(getattr(self, name) is not None for name in NONLINEAR)


BUILT_IN: tuple[Effect, ...] = (
    Effect("random_disturbance", RandomDisturbance, "Random disturbance", 0, signals.band_limited_signal(2), "input"),
    Effect("reset_error", ResetError, "Reset error", 1),
    Effect("friction", Friction, "Friction", 2),
    Effect("saturation", Saturation, "Saturation", 3),
    Effect("rate_limit", RateLimit, "Rate limit", 4),
    Effect("quantisation", Quantisation, "Quantisation", 5),
    Effect("delay", Delay, "Extra delay", 6),
    Effect("resonance", Resonance, "Resonance", 7),
    Effect("coloured_noise", ColouredNoise, "Coloured noise", 8, signals.band_limited_signal(1), "measurement"),
)
"""The nine effects of issue 18, in the spec's order; their stream slots are the places they held in it, so
every stored run's streams are the ones it drew."""

EFFECTS = tuple(effect.name for effect in BUILT_IN)
"""The built-in effects' names (what `ilcrc reproduce --rig` runs alone and together)."""

for _effect in BUILT_IN:
    register(_effect)
