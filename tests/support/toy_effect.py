"""A toy rig effect, added as any effect is: this one module (its parameters, its signal, its record) and one
`register(TOY)` line where it is used (tests/engine/test_rig_effects.py).

A sensor offset on the measurement, constant within a trial and new in every trial, drawn from the toy's own
stream slot (100: one no built-in effect has).
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from ilcrc.engine.rig.effect import Effect

__all__ = ["TOY", "ToyOffset"]


class ToyOffset(BaseModel):
    """A sensor offset, constant within a trial and new in every trial: Gaussian, standard deviation `std` (m)."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    std: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 1e-5


def _offset(
    rng: np.random.Generator, params: ToyOffset, trials: int, n_samples: int, channels: int, dt: float
) -> np.ndarray:
    return np.repeat(params.std * rng.standard_normal((trials, 1, channels)), n_samples, axis=1)


TOY = Effect("toy_offset", ToyOffset, "Toy offset", slot=100, signal=_offset, adds_to="measurement")
