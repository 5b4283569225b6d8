"""What a rig spec must satisfy on its resolved axis, each a SpecError naming the field: a strictly proper
plant, bandwidths and the resonance below Nyquist, a delay shorter than a trial, friction with one input per
output, and a drive that can give what the reference needs (saturation limit and rate limit)."""

from __future__ import annotations

import numpy as np

from ..errors import SpecError
from ..plants import Plant
from .effects import RigSpec

__all__ = ["check_rig", "needed_input"]


def needed_input(plant: Plant, reference: np.ndarray) -> np.ndarray:
    """The input (N, p) that makes `plant`, from rest, follow r(1..N-1) exactly: the least-squares solution of
    the lifted Toeplitz system of Markov parameters C A^j B (eq. (4) with D = 0), u(N-1) = u(N-2)."""
    n_samples, m, p = reference.shape[0], plant.m, plant.p
    markov = np.empty((n_samples - 1, m, p))
    v = plant.b
    for j in range(n_samples - 1):
        markov[j] = plant.c @ v
        v = plant.a @ v
    g = np.zeros((n_samples - 1, m, n_samples - 1, p))
    for j in range(n_samples - 1):
        g[j:, :, j, :] = markov[: n_samples - 1 - j]
    g2 = g.reshape((n_samples - 1) * m, (n_samples - 1) * p)
    u = np.linalg.lstsq(g2, reference[1:].reshape(-1), rcond=None)[0].reshape(n_samples - 1, p)
    return np.vstack([u, u[-1:]])


def check_rig(rig: RigSpec, plant: Plant, reference: np.ndarray, where: str) -> None:
    """SpecError for a rig this axis (true plant, reference r (N, m)) cannot have; `where` prefixes the field."""
    if not rig.effects:
        return
    field = where + "rig"
    if np.any(plant.d != 0):
        raise SpecError(field, "rig effects need a strictly proper plant (D = 0): y(i) must not depend on u(i)")
    nyquist = 0.5 / plant.dt
    for name in rig.effects:
        effect = rig.effect(name)
        if getattr(effect, "bandwidth_hz", 0.0) >= nyquist:
            raise SpecError(f"{field}.{name}.bandwidth_hz", f"must be below Nyquist, {nyquist:g} Hz")
    if rig.resonance is not None and rig.resonance.frequency_hz >= nyquist:
        raise SpecError(f"{field}.resonance.frequency_hz", f"must be below Nyquist, {nyquist:g} Hz")
    n_samples = reference.shape[0]
    if rig.delay is not None and rig.delay.samples >= n_samples:
        raise SpecError(f"{field}.delay.samples", f"{rig.delay.samples} is not shorter than a trial (N = {n_samples})")
    if rig.friction is not None and plant.p != plant.m:
        raise SpecError(
            f"{field}.friction", f"friction needs one input per output (p = m), got p = {plant.p}, m = {plant.m}"
        )
    if rig.saturation is None and rig.rate_limit is None:
        return
    u = needed_input(plant, reference)
    if rig.saturation is not None:
        need = float(np.max(np.abs(u)))
        if rig.saturation.limit < need:
            raise SpecError(
                f"{field}.saturation.limit",
                f"{rig.saturation.limit:g} is below the {need:.3g} the reference needs "
                "(peak |u| of the plant's inverse)",
            )
    if rig.rate_limit is not None:
        need = float(np.max(np.abs(np.diff(u, axis=0)))) / plant.dt
        if rig.rate_limit.rate < need:
            raise SpecError(
                f"{field}.rate_limit.rate",
                f"{rig.rate_limit.rate:g} per s is below the {need:.3g} per s the reference needs",
            )
