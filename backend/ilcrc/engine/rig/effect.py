"""What a rig effect is: one record, which the spec, the simulation, the replay and the catalog all read.

An effect names its spec model (its docstring the description the dashboard shows, its fields the effect's
parameters), the dashboard's label and a fixed stream slot: the random generator of an effect on an axis is
seeded by (the rig's seed, the axis, the slot), so that adding an effect never moves another's stream and a
stored run's rig signals regenerate as they were. An effect that adds a signal known before the run (noise,
a random disturbance) has its `signal` and says where it adds it: after the drive ("input", p channels) or
to the measurement ("measurement", m channels); the simulation and the replay both take it from there.

The built-in nine are `RigSpec`'s typed fields as well (`spec.BUILT_IN`); an effect added later is one module
with its record and one `register` line (a test registers a toy one and unregisters it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel

__all__ = ["Effect", "Signal", "effect_of", "register", "registered", "unregister"]

Signal = Callable[[np.random.Generator, Any, int, int, int, float], np.ndarray]
"""signal(rng, params, trials, n_samples, channels, dt): the effect's known input, (trials, N, channels)."""


@dataclass(frozen=True)
class Effect:
    """A rig effect: `"rig": {name: {...}}` validated by `model`, its stream slot, and its known input."""

    name: str
    model: type[BaseModel]
    label: str
    slot: int
    signal: Signal | None = None
    adds_to: Literal["input", "measurement"] | None = None


_REGISTRY: dict[str, Effect] = {}


def register(effect: Effect) -> None:
    """Make `effect` one a rig spec may name; ValueError if its name or its stream slot is taken."""
    if effect.name in _REGISTRY or effect.name == "seed":
        raise ValueError(f"a rig effect named {effect.name!r} is registered already")
    if any(other.slot == effect.slot for other in _REGISTRY.values()):
        raise ValueError(f"stream slot {effect.slot} is taken: a new effect takes a slot no effect ever had")
    if (effect.signal is None) != (effect.adds_to is None):
        raise ValueError("an effect with a known input says where it adds it (adds_to), and only such an effect")
    _REGISTRY[effect.name] = effect


def unregister(name: str) -> None:
    """Remove the effect registered as `name`."""
    del _REGISTRY[name]


def registered() -> tuple[Effect, ...]:
    """Every registered effect, in registration order (the built-in ones in the spec's order)."""
    return tuple(_REGISTRY.values())


def effect_of(name: str) -> Effect:
    """The effect registered as `name`; KeyError if there is none."""
    return _REGISTRY[name]
