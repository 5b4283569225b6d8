"""The random signals of the rig effects, reproducible from the rig's seed, the axis and the effect's stream slot
(`effect.Effect.slot`): band-limited noise (Butterworth low-pass, scaled to its standard deviation), the random
input disturbance and the coloured measurement noise made of it, and ILC's reset error."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..plants import Plant
from .effect import Signal, effect_of

__all__ = ["band_limited", "band_limited_signal", "reset_states", "rng_for"]

_SETTLE = 8.0
"""Samples discarded before band-limited noise is used, in time constants 1 / (2 pi f dt): it starts stationary."""


def rng_for(seed: int, axis: str, effect: str) -> np.random.Generator:
    """The generator of one effect on one axis, from the rig's `seed` (independent streams for every pair: the
    effect's fixed slot, not its place among the others)."""
    return np.random.default_rng([seed, "xyz".index(axis), effect_of(effect).slot])


def band_limited(
    rng: np.random.Generator, shape: tuple[int, int], *, std: float, bandwidth_hz: float, dt: float, order: int
) -> np.ndarray:
    """(samples, channels) of white Gaussian noise through butter(order, bandwidth_hz), scaled so that its
    stationary standard deviation is `std`: std / ||h||_2 with h the filter's impulse response."""
    from scipy import signal  # here, not at the top: 0.5 s to import (scipy.stats with it)

    b, a = signal.butter(order, 2.0 * bandwidth_hz * dt)
    settle = int(np.ceil(_SETTLE / (2.0 * np.pi * bandwidth_hz * dt)))
    impulse = signal.lfilter(b, a, np.r_[1.0, np.zeros(max(4 * settle, 256))])
    white = rng.standard_normal((shape[0] + settle, shape[1]))
    return std / np.linalg.norm(impulse) * signal.lfilter(b, a, white, axis=0)[settle:]


def reset_states(
    rng: np.random.Generator, plant: Plant, trials: int, *, position_std: float, velocity_std: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per trial the plant's initial state x0 (trials, n), least-norm with C x0 = p0 and C (A - I) x0 = v0 dt
    (the free response starts at p0 moving at v0), and v0 (trials, m); p0, v0 Gaussian per output."""
    m = plant.m
    p0 = position_std * rng.standard_normal((trials, m))
    v0 = velocity_std * rng.standard_normal((trials, m))
    rows = np.vstack([plant.c, plant.c @ (plant.a - np.eye(plant.n))])
    x0 = np.linalg.pinv(rows) @ np.hstack([p0, v0 * plant.dt]).T
    return x0.T, v0


def band_limited_signal(order: int) -> Signal:
    """The known input of an effect with `std` and `bandwidth_hz`: its `band_limited` noise of `order`, drawn
    for the whole run at once and cut into trials, (trials, N, channels). Order 2 is the random input
    disturbance (`effects.RandomDisturbance`), order 1 the coloured measurement noise (`effects.ColouredNoise`)."""

    def signal(
        rng: np.random.Generator, params: Any, trials: int, n_samples: int, channels: int, dt: float
    ) -> np.ndarray:
        stream = band_limited(
            rng, (trials * n_samples, channels), std=params.std, bandwidth_hz=params.bandwidth_hz, dt=dt, order=order
        )
        return stream.reshape(trials, n_samples, channels)

    return signal
